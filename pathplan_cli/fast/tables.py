"""Tabulation and the Python face of the fast path: :class:`ChunkRunner`, :func:`make_runner`.

:func:`make_runner` checks the scene (a robot alone, or a team) and tabulates every robot;
the loop (:func:`pathplan_cli.fast.loop.episodes`) takes the named tuples of
:mod:`pathplan_cli.fast.structs` only.

Tabulation (``docs/model.md``, "Known properties"). Every position is
``start + s*k`` with ``k`` in Z^2 (``r_{t+1} = r_t + v``, ``v`` in ``s*Z^2``).
When ``s`` and ``start`` are dyadic (e.g. ``s = 1`` or ``0.5``) these sums are
exact in float64, so ``Dist`` and ``|goal - p|`` can be tabulated once per scene,
with the very NumPy functions the reference calls, on the lattice covering the
arena plus a margin of ``v_max`` (so every candidate from a position inside the
arena is in the table). The tables hold ``|goal - p|`` (for Eq. 3), ``E_clsn``
(Eq. 5) and ``Dist`` (for the chosen segment's clearance bound). A lattice
point outside the arena has ``Dist = 0``, i.e. ``E_clsn = D_clsn``; a position
off the table (the robot left the arena, which happens only when ``b3 <= 0``) is
handled per candidate, with ``E_clsn = D_clsn`` and the goal distance computed
on the fly (``math.hypot``, the same libm routine as ``np.hypot``). A
non-dyadic lattice or a table above :data:`MAX_TABLE_CELLS` cells is refused
with :class:`~pathplan_cli.fast.refusal.FastPathRefused` (the reason as data):
use the reference runner (``learn.reference_chunk``) for such worlds.

Speed: ``benchmarks/bench_kernel_cpu.py`` and ``benchmarks/bench_floor.py`` (the README's
performance table holds the measured numbers); learning shrinks b2 and so widens
the policy over a long run: more survivors, more time per step
(``benchmarks/bench_learn.py``).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from pathplan_cli.config import Experiment
from pathplan_cli.core.objective import Scene, collision_term
from pathplan_cli.core.records import EpisodeBatch
from pathplan_cli.core.team import TeamScene
from pathplan_cli.errors import PathplanError
from pathplan_cli.fast.bounds import blocks
from pathplan_cli.fast.loop import episodes
from pathplan_cli.fast.refusal import FastPathRefused, Reason, Refusal
from pathplan_cli.fast.structs import (
    TEAM_REWARDS,
    Arena,
    Candidates,
    Learning,
    Model,
    Outputs,
    RewardParams,
    Robots,
    Selector,
    State,
    Work,
)

MAX_TABLE_CELLS = 50_000_000
"""Largest lattice table (cells) :func:`make_runner` builds: three float64 tables, 1.2 GB at the limit
(fig1: 53,361 cells, 1.3 MB)."""


def _dyadic_exponent(values: list[float], limit: int = 30) -> int | None:
    """Smallest q <= limit with every value * 2^q an integer (exact sums in float64), or None."""
    for q in range(limit + 1):
        if all(float(v) * 2.0**q == math.floor(float(v) * 2.0**q) for v in values):
            return q
    return None


def tabulate(scene: Scene) -> dict:
    """One robot's lattice: its tables (flat ``dg``, ``ec``, ``dist``, ``nx``, ``ny``, start point
    ``sx``, ``sy``) and the candidates in lattice steps (``nv``, ``cix``, ``ciy``, columns).
    Raises :class:`FastPathRefused` when the world cannot be tabulated exactly."""
    nonzero = np.abs(scene.candidates[scene.candidates != 0])
    s = float(nonzero.min()) if len(nonzero) else 1.0  # the lattice spacing: candidate (0, s)

    def refuse(reason: Reason, cells: int = 0) -> FastPathRefused:
        return FastPathRefused(Refusal(reason, s, tuple(float(x) for x in scene.start), cells))

    geo = scene.geometry
    lattice = scene.candidates / s
    if not np.allclose(lattice, np.round(lattice), rtol=0, atol=1e-9):  # i*0.05 is not exactly i times 0.05
        raise refuse(Reason.NOT_ONE_STEP)
    if _dyadic_exponent([s]) is None:
        raise refuse(Reason.STEP_NOT_DYADIC)
    if not np.array_equal(lattice, np.round(lattice)):
        raise refuse(Reason.NOT_ONE_STEP)
    q = _dyadic_exponent([s, *scene.start])
    if q is None:
        raise refuse(Reason.START_NOT_DYADIC)
    nv = int(np.abs(lattice).max()) if len(lattice) else 0
    reach = abs(scene.start).max() + scene.max_steps * nv * s + geo.width + geo.height
    if reach * 2.0**q >= 2.0**52:
        raise refuse(Reason.BEYOND_EXACT)
    kx_lo = math.floor((0.0 - scene.start[0]) / s) - nv
    kx_hi = math.ceil((geo.width - scene.start[0]) / s) + nv
    ky_lo = math.floor((0.0 - scene.start[1]) / s) - nv
    ky_hi = math.ceil((geo.height - scene.start[1]) / s) + nv
    nx, ny = kx_hi - kx_lo + 1, ky_hi - ky_lo + 1
    if nx * ny > MAX_TABLE_CELLS:
        raise refuse(Reason.TABLE_TOO_LARGE, nx * ny)
    # Tables, with the reference's own NumPy functions, row by row of x.
    xs = scene.start[0] + np.arange(kx_lo, kx_hi + 1) * s
    ys = scene.start[1] + np.arange(ky_lo, ky_hi + 1) * s
    dg = np.empty((nx, ny))
    ec = np.empty((nx, ny))
    dist = np.empty((nx, ny))
    rows = max(1, 200_000 // ny)
    for i in range(0, nx, rows):
        px, py = np.meshgrid(xs[i : i + rows], ys, indexing="ij")
        p = np.stack([px.ravel(), py.ravel()], axis=1)
        dg[i : i + rows] = np.hypot(*(scene.goal - p).T).reshape(px.shape)
        dist[i : i + rows] = geo.dist(p).reshape(px.shape)
        ec[i : i + rows] = collision_term(dist[i : i + rows].ravel(), scene.D_clsn, scene.L).reshape(px.shape)
    cix = lattice[:, 0].astype(np.int64)
    ciy = lattice[:, 1].astype(np.int64)
    cols = np.arange(-nv, nv + 1)
    counts = np.array([(cix == c).sum() for c in cols])
    col_h = (counts - 1) // 2
    col_k0 = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
    for c, h, k0 in zip(cols, col_h, col_k0, strict=True):
        expect = np.stack([np.full(2 * h + 1, c), np.arange(-h, h + 1)], axis=1)
        column = scene.candidates[k0 : k0 + 2 * h + 1, 0]
        if not np.array_equal(lattice[k0 : k0 + 2 * h + 1], expect) or not (column == column[0]).all():
            raise refuse(Reason.NOT_A_DISC)
    return dict(dg=dg.ravel(), ec=ec.ravel(), dist=dist.ravel(), nx=nx, ny=ny, sx=-kx_lo, sy=-ky_lo, nv=nv, s=s,
                cix=cix, ciy=ciy, cols=cols, col_h=col_h, col_k0=col_k0)  # fmt: skip


def _reward_params(experiment: Experiment) -> RewardParams:
    rw = experiment.reward
    return RewardParams(
        float(rw.c1), float(rw.c2),
        float(rw.time.alpha), float(rw.time.beta), float(rw.time.gamma), float(rw.time.delta),
        float(rw.dist.alpha), float(rw.dist.beta), float(rw.dist.gamma), float(rw.dist.delta),
    )  # fmt: skip


def _learning(experiment: Experiment) -> Learning:
    learning = experiment.learning
    return Learning(
        float(experiment.policy.temperature),
        float(learning.epsilon),
        int(learning.batch),
        int(learning.baseline),
        bool(learning.clip_weights),
    )


class ChunkRunner:
    """The compiled :data:`pathplan_cli.learn.reinforce.ChunkRunner` for one scene: a robot alone
    (a team of one) or a team.

    Call it as ``runner(scene, experiment, state, uniforms, out)``, exactly like
    :func:`~pathplan_cli.learn.reinforce.reference_chunk`; ``scene`` must be the one it
    was made for. Holds every robot's lattice tables (``table_cells`` cells in all).
    """

    def __init__(self, scene: Scene | TeamScene) -> None:
        self.scene = scene
        team = scene if isinstance(scene, TeamScene) else TeamScene.alone(scene)
        self.team = team
        tabs = []
        for name, robot in zip(team.names, team.robots, strict=True):
            try:
                tabs.append(tabulate(robot))
            except FastPathRefused as err:
                if isinstance(scene, TeamScene):  # say which robot
                    raise FastPathRefused(replace(err.refusal, robot=name)) from None
                raise
        t0 = tabs[0]
        self.nv, self.step = t0["nv"], t0["s"]
        cand = np.asarray(team.candidates, dtype=float)
        cix, ciy = t0["cix"], t0["ciy"]
        self.candidates = Candidates(
            vx=np.ascontiguousarray(cand[:, 0]),
            vy=np.ascontiguousarray(cand[:, 1]),
            ix=cix,
            iy=ciy,
            col_vx=np.ascontiguousarray(cand[t0["col_k0"], 0]),  # each column's vx, as its candidates hold it
            col_h=t0["col_h"],
            col_k0=t0["col_k0"],
            nv=self.nv,
            step=float(self.step),
            v_max=float(np.hypot(cand[:, 0], cand[:, 1]).max()),
            **blocks(t0["col_h"], t0["col_k0"], cand[:, 0], cand[:, 1]),
        )
        rs = team.robots
        self.robots = Robots(
            goal_dist=np.concatenate([t["dg"] for t in tabs]),
            E_clsn=np.concatenate([t["ec"] for t in tabs]),
            dist=np.concatenate([t["dist"] for t in tabs]),
            table_start=np.concatenate([[0], np.cumsum([t["nx"] * t["ny"] for t in tabs])]).astype(np.int64),
            nx=np.array([t["nx"] for t in tabs], np.int64),
            ny=np.array([t["ny"] for t in tabs], np.int64),
            start_ix=np.array([t["sx"] for t in tabs], np.int64),
            start_iy=np.array([t["sy"] for t in tabs], np.int64),
            start=np.array([s.start for s in rs], float),
            goal=np.array([s.goal for s in rs], float),
            v0=np.array([s.v0 for s in rs], float),
            goal_radius=np.array([s.goal_radius for s in rs], float),
            rho=np.array(team.radii, float),
            dist_start=np.array([float(s.geometry.dist(s.start[None])[0]) for s in rs], float),
            ec_lo=np.array([t["ec"].min() for t in tabs], float),
            ec_hi=np.array([t["ec"].max() for t in tabs], float),
        )
        geo = rs[0].geometry
        polys = geo.polygons
        allv = np.concatenate(polys) if polys else np.zeros((0, 2))
        L_rr, D_rr = team.rep if team.rep is not None else (1.0, 0.0)
        self.arena = Arena(
            W=float(geo.width),
            H=float(geo.height),
            poly_x=np.ascontiguousarray(allv[:, 0], dtype=float),
            poly_y=np.ascontiguousarray(allv[:, 1], dtype=float),
            poly_off=np.concatenate([[0], np.cumsum([len(p) for p in polys])]).astype(np.int64),
            circles=np.ascontiguousarray(geo.circles, dtype=float).reshape(-1, 3),
            max_steps=int(team.max_steps),
            D_clsn=float(rs[0].D_clsn),
            inter=np.array(
                [
                    float(team.rep is not None),
                    L_rr,
                    D_rr,
                    float(team.att is not None),
                    team.att or 0.0,
                    float(team.predict),
                ]
            ),
            team_reward=TEAM_REWARDS.index(team.team_reward),
        )
        nx, ny = team.cells
        self.selector = Selector(bool(team.per_robot), int(nx), int(ny), float(geo.width), float(geo.height))

    @property
    def table_cells(self) -> int:
        return int(self.robots.table_start[-1])

    @property
    def weight_rows(self) -> int:
        """Rows of the flat weights: robot rows x cells."""
        return (self.team.size if self.team.per_robot else 1) * self.team.n_cells

    def _run(self, experiment: Experiment, st: State, uniforms: np.ndarray, fixed: np.ndarray, out: EpisodeBatch):
        model = Model(
            self.robots, self.candidates, self.arena, self.selector, _reward_params(experiment), _learning(experiment)
        )
        outputs = Outputs(*(getattr(out, name) for name in Outputs._fields))  # the batch's arrays, by name
        return episodes(model, st, uniforms, fixed, outputs, Work.empty(len(self.candidates.vx)))

    def deterministic(self, experiment: Experiment, weights: np.ndarray) -> EpisodeBatch:
        """The argmin path (``learn.evaluate.deterministic``, Figs. 5-6) for each of ``n`` weight sets,
        compiled (the loop's argmin mode): row ``i`` of the batch is the episode at ``weights[i]``;
        ``eligibility`` is NaN (not computed). ``weights``: (n, terms) or (terms,) shared vectors
        (copied to every weight row), or (n, rows, terms)."""
        nt, rows = self.team.n_terms, self.weight_rows
        b = np.asarray(weights, dtype=float)
        if b.ndim <= 2 and b.shape[-1:] == (nt,):
            b = np.repeat(np.atleast_2d(b)[:, None, :], rows, axis=1)
        if b.ndim != 3 or b.shape[1:] != (rows, nt):
            raise PathplanError(
                f"fast path: deterministic weights must be (n, {nt}) or (n, {rows}, {nt}), got {b.shape}"
            )
        b = np.ascontiguousarray(b)
        out = self.scene.new_batch(len(b))
        st = State(np.zeros((rows, nt)), np.zeros((rows, nt)), np.zeros(2))
        uniforms = np.zeros((0, self.scene.draws))
        failed = self._run(experiment, st, uniforms, b, out)
        if failed:
            raise PathplanError(
                f"weights: E_v = b·E is not finite for {failed} of {len(b)} weight vectors "
                "(use weights of a sane magnitude, e.g. below 1e6)"
            )
        out.n = len(b)
        return out

    def __call__(self, scene, experiment: Experiment, state, uniforms: np.ndarray, out: EpisodeBatch) -> None:
        if scene is not self.scene:
            raise PathplanError("fast path: this runner was tabulated for another scene; call make_runner again")
        uniforms = np.ascontiguousarray(uniforms, dtype=float)
        n = uniforms.shape[0]
        if uniforms.ndim != 2 or uniforms.shape[1] != scene.draws:
            raise PathplanError(f"fast path: uniforms must be (n, {scene.draws}), got {uniforms.shape}")
        if n > out.capacity or out.max_steps != scene.max_steps:
            raise PathplanError(f"fast path: batch buffer too small ({out.capacity} rows) for {n} episodes")
        nt, rows = self.team.n_terms, self.weight_rows
        if np.size(state.b) != rows * nt:
            raise PathplanError(
                f"fast path: weights of shape {np.shape(state.b)}, the scene plans with {rows} rows of {nt} terms"
            )
        st = State(
            b=np.array(state.b, dtype=float).reshape(rows, nt),
            grad=np.array(state.grad, dtype=float).reshape(rows, nt),
            counters=np.array([state.episode, state.baseline], dtype=float),
        )
        self._run(experiment, st, uniforms, np.zeros((0, rows, nt)), out)
        out.n = n
        state.b[:] = st.b.reshape(state.b.shape)  # in place, as apply_update does
        state.grad[:] = st.grad.reshape(state.grad.shape)
        state.episode = int(st.counters[0])
        state.baseline = float(st.counters[1])


def make_runner(scene: Scene | TeamScene) -> ChunkRunner:
    """The compiled chunk runner for ``scene`` (tables built once; see the module docstring).

    The experiment is read at every call (the tables depend on the scene only). Raises
    :class:`~pathplan_cli.fast.refusal.FastPathRefused` when a robot's world cannot be tabulated exactly.
    """
    return ChunkRunner(scene)
