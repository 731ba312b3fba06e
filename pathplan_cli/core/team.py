"""The planning model: a team of R >= 1 robots, its scene and its one rollout (the paper's Sect. 5;
a robot alone is a team of one, and its episode is the paper's).

Each robot is a :class:`~pathplan_cli.core.objective.Scene` of its own (its start,
goal, initial velocity, goal radius and disc) in the shared world, driven by a
:class:`~pathplan_cli.core.episode.Walk`; the team adds the interaction columns of
:mod:`pathplan_cli.core.interaction` to every robot's term matrix. At step ``t``
every robot that has not arrived chooses its velocity against the others'
positions at time ``t``, then all move at once (``docs/model.md``, section 13).
An arrived robot stops and stays where it is, still seen by the others.
:func:`rollout` is the episode of a robot alone: :func:`team_rollout` of a team of one.

Weights are selected per robot step (:meth:`TeamScene.rows`): one shared vector, a row
per robot (``weight_field: {kind: robot}``), a row per cell of a step field (Sect. 4.3),
or a row per robot and cell; the eligibility of a row sums ``e_k(t)`` over the robot steps
that used it (Eq. 14; ``docs/model.md``, sections 11 and 13).

Randomness: a team of ``R`` reads ``R * max_steps`` uniforms per episode, robot
``i`` at step ``t`` using ``u[t * R + i]`` (for ``R = 1``, section 8's contract).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from pathplan_cli.config import Experiment, Reward, World
from pathplan_cli.core.episode import Episode, Steps
from pathplan_cli.core.interaction import attraction_term, repulsion_term
from pathplan_cli.core.objective import TERMS, Scene
from pathplan_cli.core.records import EpisodeBatch
from pathplan_cli.core.team_walk import TeamWalk
from pathplan_cli.errors import PathplanError


def is_team(world: World, experiment: Experiment) -> bool:
    """A world with ``robots:``, or an experiment with interaction terms, runs as a team."""
    return world.robots is not None or experiment.objective.interaction is not None


def one_robot(world: World, experiment: Experiment, what: str) -> None:
    """Refuse several robots or interaction terms where ``what`` plans one robot, naming the world.
    A ``robots:`` list of one with no interaction term is the classic world and passes."""
    why = [f"{len(world.team)} robots"] if len(world.team) > 1 else []
    if experiment.objective.interaction is not None:
        why.append("interaction terms (objective.interaction)")
    if why:
        raise PathplanError(
            f"{world.name}: {' and '.join(why)}; {what} plans one robot (a team: plan, evaluate, learn, sweep, tune, bench)"
        )


def build_scene(world: World, experiment: Experiment) -> Scene | TeamScene:
    """The scene a run plans in: a :class:`TeamScene` for a team (:func:`is_team`), else a :class:`Scene`."""
    return TeamScene.build(world, experiment) if is_team(world, experiment) else Scene.build(world, experiment)


@dataclass(frozen=True)
class TeamScene:
    """Everything fixed for a team's episode: one scene per robot and the interaction constants.

    ``robots``: the robots' scenes (same world, candidates and constants); ``names``;
    ``radii`` (R,); ``rep``: ``(L_rr, D_rr)`` or None; ``att``: ``d_0`` or None;
    ``team_reward``: ``mean``, ``worst`` or ``goal`` (how :func:`combine` makes the team reward);
    ``per_robot``: each robot learns its own weights (``objective.weight_field: {kind: robot}``); ``predict``: the
    repulsion's gap is taken against the others' steps predicted from their last velocities (``repulsion.predict``).
    """

    robots: tuple[Scene, ...]
    names: tuple[str, ...]
    radii: np.ndarray
    rep: tuple[float, float] | None
    att: float | None
    team_reward: str = "mean"
    per_robot: bool = False
    predict: bool = False

    @classmethod
    def build(cls, world: World, experiment: Experiment) -> TeamScene:
        wf = experiment.objective.weight_field
        base = Scene.build(world, experiment)
        scenes = []
        for r in world.team:
            geo = dataclasses.replace(base.geometry, robot_radius=float(r.robot_radius))
            scenes.append(
                dataclasses.replace(
                    base,
                    geometry=geo,
                    start=np.array(r.start, dtype=float),
                    goal=np.array(r.goal, dtype=float),
                    v0=np.array(r.initial_velocity, dtype=float),
                    goal_radius=float(r.goal_radius),
                )
            )
        terms = dict(experiment.objective.interaction_terms())
        rep = terms.get("rep")
        att = terms.get("att")
        return cls(
            robots=tuple(scenes),
            names=tuple(r.name for r in world.team),
            radii=np.array([r.robot_radius for r in world.team], dtype=float),
            rep=None if rep is None else (float(rep.L_rr), float(rep.D_rr)),
            att=None if att is None else float(att.d_0),
            team_reward=experiment.reward.team,
            per_robot=wf is not None and wf.kind == "robot",
            predict=rep is not None and rep.predict,
        )

    @classmethod
    def alone(cls, scene: Scene) -> TeamScene:
        """A robot alone as a team of one: no interaction term, the scene's own weights."""
        return cls(robots=(scene,), names=("robot",), radii=np.array([scene.geometry.robot_radius]), rep=None, att=None)

    @property
    def size(self) -> int:
        return len(self.robots)

    @property
    def max_steps(self) -> int:
        return self.robots[0].max_steps

    @property
    def candidates(self) -> np.ndarray:
        return self.robots[0].candidates

    @property
    def term_names(self) -> tuple[str, ...]:
        """Columns of every robot's term matrix: ``goal, smth, clsn`` then ``rep``, ``att`` if present."""
        return TERMS + (("rep",) if self.rep else ()) + (("att",) if self.att is not None else ())

    @property
    def n_terms(self) -> int:
        return len(self.term_names)

    @property
    def cells(self) -> tuple[int, int]:
        """The step field's ``(nx, ny)`` (``(1, 1)``: no field)."""
        return self.robots[0].cells

    @property
    def n_cells(self) -> int:
        return self.robots[0].n_cells

    def rows(self, weights) -> np.ndarray:
        """The weights as ``(robot rows, cells, terms)``: robot ``i`` at cell ``c`` plans with
        ``rows[i if per_robot else 0, c]``. Accepts ``(n,)`` shared (every row), ``(R, n)`` per robot,
        ``(C, n)`` per cell, ``(R, C, n)`` or ``(R * C, n)`` per robot and cell."""
        b = np.asarray(weights, dtype=float)
        n, C = self.n_terms, self.n_cells
        R = self.size if self.per_robot else 1
        if b.shape == (n,):  # one vector: every row the same
            return np.broadcast_to(b, (R, C, n))
        if b.size != R * C * n or b.shape[-1] != n:
            per = f"{R} robot rows x {C} cells x {n} terms {self.term_names}"
            raise ValueError(f"weights of shape {b.shape}, the scene plans with {per}")
        return b.reshape(R, C, n)

    @property
    def draws(self) -> int:
        """Uniforms one episode reads: one per robot and step."""
        return self.max_steps * self.size

    def new_batch(self, capacity: int) -> EpisodeBatch:
        return EpisodeBatch.empty(capacity, self.max_steps, self.n_terms, self.size)

    def terms(
        self, i: int, r: np.ndarray, v_prev: np.ndarray, positions: np.ndarray, steps: np.ndarray | None = None
    ) -> np.ndarray:
        """``(K, 3 + m)`` term matrix of robot ``i`` at ``r`` after ``v_prev``, against the
        others at ``positions`` (R, 2; row ``i`` is robot ``i`` itself, ignored). ``steps`` (R, 2):
        the step each robot is predicted to take (:attr:`TeamWalk.predicted`), needed if :attr:`predict`."""
        E = self.robots[i].terms(r, v_prev)
        if self.rep is None and self.att is None:
            return E
        others = np.delete(positions, i, axis=0)
        r_next = r + self.candidates
        cols = [E]
        if self.rep is not None:
            gap0 = self.radii[i] + np.delete(self.radii, i)
            if self.predict:
                if steps is None:
                    raise ValueError("a predictive repulsion needs the others' predicted steps")
                ahead = others + np.delete(steps, i, axis=0)
                cols.append(repulsion_term(r_next, others, gap0, *self.rep, r=r, others_next=ahead)[:, None])
            else:
                cols.append(repulsion_term(r_next, others, gap0, *self.rep)[:, None])
        if self.att is not None:
            cols.append(attraction_term(r_next, others, self.att)[:, None])
        return np.hstack(cols)


@dataclass(frozen=True)
class TeamEpisode:
    """One team episode: each robot's :class:`Episode` (its ``R`` its own, its
    ``min_clearance`` to obstacles, walls and the other robots), the robot-robot
    collisions ``(i, j, t)`` (segments ``t-1 -> t`` of both came within ``rho_i + rho_j``),
    the closest two centres came, and the team's reward and eligibility."""

    robots: tuple[Episode, ...]
    names: tuple[str, ...]
    pair_collisions: tuple[tuple[int, int, int], ...]
    min_robot_distance: float
    R: float
    R_time: float
    R_dist: float
    eligibility: np.ndarray
    weights: np.ndarray
    robot_eligibility: np.ndarray | None = None  # (R, 3 + m): row i the sum over robot i's steps
    gradient: np.ndarray | None = None  # shaped like the weights: each weight row's eligibility

    @property
    def steps(self) -> int:
        return max(ep.steps for ep in self.robots)

    @property
    def arrived(self) -> bool:
        return all(ep.arrived for ep in self.robots)

    @property
    def makespan(self) -> int | None:
        """The last arrival time, if all arrived."""
        return self.steps if self.arrived else None

    def summary(self) -> dict:
        """JSON-ready (the ``plan --json`` object of a team)."""
        robots = []
        for name, ep in zip(self.names, self.robots, strict=True):
            d = ep.summary()
            d.pop("weights")
            robots.append({"name": name, **d})
        return {
            "robots": robots,
            "arrived": self.arrived,
            "makespan": self.makespan,
            "sum_of_arrival_times": sum(ep.arrival_time for ep in self.robots) if self.arrived else None,
            "steps": self.steps,
            "min_inter_robot_distance": self.min_robot_distance if np.isfinite(self.min_robot_distance) else None,
            "collision_pairs": [
                {"robots": [self.names[i], self.names[j]], "step": t} for i, j, t in self.pair_collisions
            ],
            "R": self.R,
            "R_time": self.R_time,
            "R_dist": self.R_dist,
            "weights": self.weights.tolist(),
            "eligibility": self.eligibility.tolist(),
        }


def combine(values: list[tuple[float, float, float]], how: str, contact: bool) -> tuple[float, float, float]:
    """The team's ``(R, R_time, R_dist)`` from the robots' (:meth:`TeamWalk.reward`): the mean of each, or the
    worst robot's; ``goal``: 0 if the episode had a robot-robot ``contact``, else the mean (section 13)."""
    if how == "worst":
        return min(values, key=lambda v: v[0])
    if how == "goal" and contact:
        return 0.0, 0.0, 0.0
    n = len(values)
    return tuple(sum(v[k] for v in values) / n for k in range(3))  # type: ignore[return-value]


def team_rollout(
    team: TeamScene,
    weights: np.ndarray,
    temperature: float,
    reward: Reward,
    uniforms: np.ndarray | None = None,
) -> TeamEpisode:
    """Plan one episode of the team with ``weights`` (any shape :meth:`TeamScene.rows` takes).

    ``uniforms=None``: deterministic (every robot takes its argmin); otherwise
    ``uniforms`` (R * max_steps,), robot ``i`` at step ``t`` reading ``u[t * R + i]``.
    The joint policy is the product of the robots' Boltzmann policies (section 13):
    ``robot_eligibility`` row ``i`` is the sum over robot ``i``'s steps of its ``e_k(t)``,
    ``eligibility`` their sum over robots, ``gradient`` the eligibility of each weight row
    (shaped like ``weights``).
    """
    b = np.asarray(weights, dtype=float)
    rows = team.rows(b)  # (robot rows, cells, terms)
    R, C, n_terms = team.size, team.n_cells, team.n_terms
    walk = TeamWalk(team)
    steps = [Steps(team.candidates) for _ in range(R)]
    cells: list[list[int]] = [[] for _ in range(R)]
    elig = np.zeros((R, n_terms))
    cell_elig = np.zeros((R, C, n_terms))  # robot i's e_k summed per cell
    while not walk.done:
        chosen = {}
        for i in walk.live:  # every robot chooses against the others' positions at t
            r = walk.walks[i].r
            c = team.robots[i].cell(r) if C > 1 else 0
            u = None if uniforms is None else float(uniforms[walk.t * R + i])
            k, e = steps[i].choose(walk.terms(i), rows[i if team.per_robot else 0, c], temperature, u)  # b at r_t
            elig[i] += e  # Eq. (14) of robot i's own policy
            cell_elig[i, c] += e
            cells[i].append(c)
            chosen[i] = k
        walk.step(chosen)  # all move at once; an arrived robot stays put
    episodes = []
    parts = []
    for i, w in enumerate(walk.walks):
        Ri, r_time, r_dist = walk.reward(i, reward)  # R_dist: obstacles, walls (and robots unless goal)
        parts.append((Ri, r_time, r_dist))
        episodes.append(
            steps[i].episode(
                w,
                n_terms,
                eligibility=elig[i].copy(),
                cells=np.array(cells[i], dtype=np.int64),
                cell_eligibility=cell_elig[i].copy(),
                min_clearance=walk.clearance(i),
                R=Ri,
                R_time=r_time,
                R_dist=r_dist,
                weights=(rows[i if team.per_robot else 0, 0] if C == 1 else rows[i if team.per_robot else 0]).copy(),
            )
        )
    R_team, R_time, R_dist = combine(parts, team.team_reward, walk.contact)
    total = _robot_sum(elig)
    if team.per_robot:
        gradient = cell_elig if C > 1 else elig.copy()
    else:
        gradient = _robot_sum(cell_elig) if C > 1 else total.copy()
    if gradient.size == b.size:  # shaped like the weights given (one vector on a field: a row per cell)
        gradient = gradient.reshape(b.shape)
    return TeamEpisode(
        robots=tuple(episodes),
        names=team.names,
        pair_collisions=tuple(walk.pair_collisions),
        min_robot_distance=walk.min_distance,
        R=R_team,
        R_time=R_time,
        R_dist=R_dist,
        eligibility=total,
        weights=b.copy(),
        robot_eligibility=elig,
        gradient=gradient,
    )


def _robot_sum(x: np.ndarray) -> np.ndarray:
    """``x[0] + x[1] + ...`` in robot order (the compiled loop's order of the sum)."""
    total = x[0].copy()
    for i in range(1, len(x)):
        total += x[i]
    return total


def rollout(
    scene: Scene,
    weights: np.ndarray,
    temperature: float,
    reward: Reward,
    uniforms: np.ndarray | None = None,
) -> Episode:
    """Plan one episode of a robot alone with weights ``b`` (3,), or a field of them (C, 3) for
    ``scene.cells``: :func:`team_rollout` of a team of one (Eq. 1-7, 14; Sect. 4.1).

    ``uniforms=None``: deterministic (argmin, the paper's Figs. 5-6); otherwise
    Boltzmann sampling at ``temperature`` with ``uniforms`` (max_steps,) in [0, 1).
    ``prob`` and ``eligibility`` are evaluated at ``temperature`` in both modes.
    """
    b = np.asarray(weights, dtype=float)
    if b.ndim == 2 and len(b) == 1:
        b = b[0]
    if b.ndim == 2 and len(b) != scene.n_cells:
        raise ValueError(f"weights for {len(b)} cells, the scene's field has {scene.n_cells}")
    ep = team_rollout(TeamScene.alone(scene), b, temperature, reward, uniforms).robots[0]  # one vector: every cell
    return dataclasses.replace(ep, weights=np.asarray(weights, dtype=float).copy())
