"""Tabulation and the Python face of the fast path: :class:`ChunkRunner`, :func:`make_runner`.

:func:`make_runner` checks the scene and tabulates it; the kernel
(:func:`pathplan_cli.fast.chunk.learn_chunk`) takes the named tuples of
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
non-dyadic lattice or a table above :data:`MAX_TABLE_CELLS` cells raises
:class:`~pathplan_cli.errors.PathplanError`: use the reference runner
(``learn.reference_chunk``) for such worlds.

Speed (fig1, K = 709, 2-core VM shared with other jobs): ~2.7 ns per candidate
per step over the first episodes (``pathplan bench``); learning shrinks b2 and
so widens the policy over a long run: more survivors, more time per step. See
``benchmarks/bench_learn.py``.
"""

from __future__ import annotations

import math

import numpy as np

from pathplan_cli.config import Experiment
from pathplan_cli.core.objective import Scene, collision_term
from pathplan_cli.core.records import EpisodeBatch
from pathplan_cli.errors import PathplanError
from pathplan_cli.fast.argmin import argmin_chunk
from pathplan_cli.fast.chunk import learn_chunk
from pathplan_cli.fast.structs import Candidates, Cells, Learning, Outputs, RewardParams, State, Tables, Work, World

MAX_TABLE_CELLS = 50_000_000
"""Largest lattice table (cells) :func:`make_runner` builds: three float64 tables, 1.2 GB at the limit
(fig1: 53,361 cells, 1.3 MB)."""


def _dyadic_exponent(values: list[float], limit: int = 30) -> int | None:
    """Smallest q <= limit with every value * 2^q an integer, or None."""
    for q in range(limit + 1):
        if all(float(v) * 2.0**q == math.floor(float(v) * 2.0**q) for v in values):
            return q
    return None


class ChunkRunner:
    """The compiled :data:`pathplan_cli.learn.reinforce.ChunkRunner` for one scene.

    Call it as ``runner(scene, experiment, state, uniforms, out)``, exactly like
    :func:`~pathplan_cli.learn.reinforce.reference_chunk`; ``scene`` must be the one it
    was made for. Holds the lattice tables (``table_cells`` cells).
    """

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        nonzero = np.abs(scene.candidates[scene.candidates != 0])
        s = float(nonzero.min()) if len(nonzero) else 1.0  # the lattice spacing: candidate (0, s)
        geo = scene.geometry
        lattice = scene.candidates / s
        if not np.array_equal(lattice, np.round(lattice)):
            raise PathplanError("fast path: candidate velocities are not on one lattice s*Z^2")
        nv = int(np.abs(lattice).max()) if len(lattice) else 0
        reach = abs(scene.start).max() + scene.max_steps * nv * s + geo.width + geo.height
        q = _dyadic_exponent([s, *scene.start])
        if q is None or reach * 2.0**q >= 2.0**52:
            raise PathplanError(
                f"fast path: positions start + s*Z^2 (s = {s}, start = {scene.start.tolist()}) are not exact "
                "in float64 (s and start must be multiples of a power of two, such as 1 or 0.5); "
                "use the reference runner (learn.reference_chunk) for this world"
            )
        kx_lo = math.floor((0.0 - scene.start[0]) / s) - nv
        kx_hi = math.ceil((geo.width - scene.start[0]) / s) + nv
        ky_lo = math.floor((0.0 - scene.start[1]) / s) - nv
        ky_hi = math.ceil((geo.height - scene.start[1]) / s) + nv
        nx, ny = kx_hi - kx_lo + 1, ky_hi - ky_lo + 1
        if nx * ny > MAX_TABLE_CELLS:
            raise PathplanError(
                f"fast path: the lattice table would have {nx * ny:.3g} cells (> {MAX_TABLE_CELLS:.0e}); "
                "use a coarser candidates.step or the reference runner (learn.reference_chunk)"
            )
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
        self.nv, self.step = nv, s
        self.tables = Tables(dg.ravel(), ec.ravel(), dist.ravel(), nx, ny, -kx_lo, -ky_lo)
        # Candidates in lattice steps, and their columns (vx ascending, vy ascending).
        cix = lattice[:, 0].astype(np.int64)
        ciy = lattice[:, 1].astype(np.int64)
        cols = np.arange(-nv, nv + 1)
        counts = np.array([(cix == c).sum() for c in cols])
        col_h = (counts - 1) // 2
        col_k0 = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
        for c, h, k0 in zip(cols, col_h, col_k0, strict=True):
            expect = np.stack([np.full(2 * h + 1, c), np.arange(-h, h + 1)], axis=1)
            if not np.array_equal(lattice[k0 : k0 + 2 * h + 1], expect):
                raise PathplanError("fast path: candidate set is not a symmetric lattice disc in vx, vy order")
        cand = np.asarray(scene.candidates, dtype=float)
        self.candidates = Candidates(
            vx=np.ascontiguousarray(cand[:, 0]),
            vy=np.ascontiguousarray(cand[:, 1]),
            ix=cix,
            iy=ciy,
            off=((cix + nv) * ny + ciy).astype(np.uint64),
            col_vx=cols * s,
            col_h=col_h,
            col_k0=col_k0,
            nv=nv,
        )
        polys = geo.polygons
        allv = np.concatenate(polys) if polys else np.zeros((0, 2))
        self.world = World(
            W=float(geo.width),
            H=float(geo.height),
            rho=float(geo.robot_radius),
            poly_x=np.ascontiguousarray(allv[:, 0], dtype=float),
            poly_y=np.ascontiguousarray(allv[:, 1], dtype=float),
            poly_off=np.concatenate([[0], np.cumsum([len(p) for p in polys])]).astype(np.int64),
            circles=np.ascontiguousarray(geo.circles, dtype=float).reshape(-1, 3),
            start_x=float(scene.start[0]),
            start_y=float(scene.start[1]),
            goal_x=float(scene.goal[0]),
            goal_y=float(scene.goal[1]),
            v0_x=float(scene.v0[0]),
            v0_y=float(scene.v0[1]),
            goal_radius=float(scene.goal_radius),
            max_steps=int(scene.max_steps),
            D_clsn=float(scene.D_clsn),
            dist_start=float(geo.dist(scene.start[None])[0]),
        )

    @property
    def table_cells(self) -> int:
        return self.tables.nx * self.tables.ny

    def _reward_params(self, experiment: Experiment) -> RewardParams:
        rw = experiment.reward
        return RewardParams(
            float(rw.c1), float(rw.c2),
            float(rw.time.alpha), float(rw.time.beta), float(rw.time.gamma), float(rw.time.delta),
            float(rw.dist.alpha), float(rw.dist.beta), float(rw.dist.gamma), float(rw.dist.delta),
        )  # fmt: skip

    def deterministic(self, experiment: Experiment, weights: np.ndarray) -> EpisodeBatch:
        """The argmin path (``learn.evaluate.deterministic``, Figs. 5-6) for each row of ``weights``
        (n, 3) or (3,), compiled (:mod:`pathplan_cli.fast.argmin`): row ``i`` of the batch is the path
        at ``weights[i]``; ``eligibility`` is NaN (not computed). Global weights only."""
        b = np.ascontiguousarray(np.atleast_2d(np.asarray(weights, dtype=float)))
        if b.ndim != 2 or b.shape[1] != 3:
            raise PathplanError(f"fast path: deterministic weights must be (n, 3), got {b.shape}")
        if self.scene.n_cells > 1:
            raise PathplanError("fast path: the compiled deterministic rollout takes global weights, not a field")
        out = EpisodeBatch.empty(len(b), self.scene.max_steps)
        outputs = Outputs(*(getattr(out, name) for name in Outputs._fields))
        work = Work.empty(len(self.candidates.vx))
        rp = self._reward_params(experiment)
        failed = argmin_chunk(self.tables, self.candidates, self.world, rp, b, outputs, work)
        if failed:
            raise PathplanError(
                f"weights: E_v = b·E is not finite for {failed} of {len(b)} weight vectors "
                "(use weights of a sane magnitude, e.g. below 1e6)"
            )
        out.n = len(b)
        return out

    def __call__(self, scene: Scene, experiment: Experiment, state, uniforms: np.ndarray, out: EpisodeBatch) -> None:
        if scene is not self.scene:
            raise PathplanError("fast path: this runner was tabulated for another scene; call make_runner again")
        uniforms = np.ascontiguousarray(uniforms, dtype=float)
        n = uniforms.shape[0]
        if uniforms.ndim != 2 or uniforms.shape[1] != scene.max_steps:
            raise PathplanError(f"fast path: uniforms must be (n, {scene.max_steps}), got {uniforms.shape}")
        if n > out.capacity or out.max_steps != scene.max_steps:
            raise PathplanError(f"fast path: batch buffer too small ({out.capacity} rows) for {n} episodes")
        lp = experiment.learning
        rp = self._reward_params(experiment)
        learning = Learning(
            float(experiment.policy.temperature),
            float(lp.epsilon),
            int(lp.batch),
            int(lp.baseline),
            bool(lp.clip_weights),
        )
        st = State(
            b=np.ascontiguousarray(state.b, dtype=float).reshape(-1, 3).copy(),
            grad=np.ascontiguousarray(state.grad, dtype=float).reshape(-1, 3).copy(),
            counters=np.array([state.episode, state.baseline], dtype=float),
        )
        outputs = Outputs(*(getattr(out, name) for name in Outputs._fields))  # EpisodeBatch's arrays, by name
        work = Work.empty(len(self.candidates.vx))
        if len(st.b) != scene.n_cells:
            raise PathplanError(f"fast path: weights for {len(st.b)} cells, the scene's field has {scene.n_cells}")
        cells = Cells(scene.cells[0], scene.cells[1], scene.cell(scene.start), np.zeros((len(st.b), 3)))
        learn_chunk(self.tables, self.candidates, self.world, rp, learning, st, uniforms, outputs, work, cells)
        out.n = n
        state.b[:] = st.b.reshape(state.b.shape)  # in place, as apply_update does
        state.grad[:] = st.grad.reshape(state.grad.shape)
        state.episode = int(st.counters[0])
        state.baseline = float(st.counters[1])


def make_runner(scene: Scene, experiment: Experiment | None = None) -> ChunkRunner:
    """The compiled chunk runner for ``scene`` (tables built once; see the module docstring).

    ``experiment`` is read at every call, not here (the tables depend on the
    scene only); it is accepted for symmetry with ``learn.run``. Raises
    :class:`~pathplan_cli.errors.PathplanError` when the world cannot be tabulated exactly.
    """
    return ChunkRunner(scene)
