"""Several robots (the paper's Sect. 5): the team's scene and one team episode.

Each robot is a :class:`~pathplan_cli.core.objective.Scene` of its own (its start,
goal, initial velocity, goal radius and disc) in the shared world, driven by a
:class:`~pathplan_cli.core.episode.Walk`; the team adds the interaction columns of
:mod:`pathplan_cli.core.interaction` to every robot's term matrix. At step ``t``
every robot that has not arrived chooses its velocity against the others'
positions at time ``t``, then all move at once (``docs/model.md``, section 13).
An arrived robot stops and stays where it is, still seen by the others.
One robot without interaction terms is exactly :func:`~pathplan_cli.core.episode.rollout`.

Randomness: a team of ``R`` reads ``R * max_steps`` uniforms per episode, robot
``i`` at step ``t`` using ``u[t * R + i]`` (for ``R = 1``, section 8's contract).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from pathplan_cli.config import Experiment, Reward, World
from pathplan_cli.core.episode import Episode, Steps, Walk
from pathplan_cli.core.interaction import attraction_term, closest_approach, repulsion_term
from pathplan_cli.core.objective import TERMS, Scene
from pathplan_cli.core.records import TeamBatch, pairs
from pathplan_cli.core.reward import episode_reward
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
    ``combine``: ``mean`` or ``worst`` (the team reward); ``per_robot``: each robot
    learns its own weights (``objective.weight_field: {kind: robot}``).
    """

    robots: tuple[Scene, ...]
    names: tuple[str, ...]
    radii: np.ndarray
    rep: tuple[float, float] | None
    att: float | None
    combine: str = "mean"
    per_robot: bool = False

    @classmethod
    def build(cls, world: World, experiment: Experiment) -> TeamScene:
        wf = experiment.objective.weight_field
        if wf is not None and wf.kind != "robot":
            raise PathplanError(
                "`objective.weight_field`: a `step` field is not available with several robots or interaction "
                "terms (`kind: robot` gives each robot its own weights)"
            )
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
            combine=experiment.reward.team,
            per_robot=wf is not None,
        )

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
    def draws(self) -> int:
        """Uniforms one episode reads: one per robot and step."""
        return self.max_steps * self.size

    def new_batch(self, capacity: int) -> TeamBatch:
        return TeamBatch.empty(capacity, self.max_steps, self.n_terms, self.size)

    def terms(self, i: int, r: np.ndarray, v_prev: np.ndarray, positions: np.ndarray) -> np.ndarray:
        """``(K, 3 + m)`` term matrix of robot ``i`` at ``r`` after ``v_prev``, against the
        others at ``positions`` (R, 2; row ``i`` is robot ``i`` itself, ignored)."""
        E = self.robots[i].terms(r, v_prev)
        if self.rep is None and self.att is None:
            return E
        others = np.delete(positions, i, axis=0)
        r_next = r + self.candidates
        cols = [E]
        if self.rep is not None:
            gap0 = self.radii[i] + np.delete(self.radii, i)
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


def combine(values: list[tuple[float, float, float]], how: str) -> tuple[float, float, float]:
    """The team's ``(R, R_time, R_dist)`` from the robots': the mean of each, or the worst robot's."""
    if how == "worst":
        return min(values, key=lambda v: v[0])
    n = len(values)
    return tuple(sum(v[k] for v in values) / n for k in range(3))  # type: ignore[return-value]


def team_rollout(
    team: TeamScene,
    weights: np.ndarray,
    temperature: float,
    reward: Reward,
    uniforms: np.ndarray | None = None,
) -> TeamEpisode:
    """Plan one team episode with the shared weights ``b`` (3 + m,), or per-robot weights
    (R, 3 + m), robot ``i`` using row ``i``.

    ``uniforms=None``: deterministic (every robot takes its argmin); otherwise
    ``uniforms`` (R * max_steps,), robot ``i`` at step ``t`` reading ``u[t * R + i]``.
    The joint policy is the product of the robots' Boltzmann policies (section 13):
    ``robot_eligibility`` row ``i`` is the sum over robot ``i``'s steps of its ``e_k(t)``
    (the eligibility of per-robot row ``i``), ``eligibility`` their sum over robots
    (the eligibility of shared weights).
    """
    b = np.asarray(weights, dtype=float)
    R = team.size
    if b.shape not in ((team.n_terms,), (R, team.n_terms)):
        raise ValueError(f"weights of shape {b.shape}, the team's terms are {team.term_names} for {R} robots")
    rows = np.broadcast_to(b, (R, team.n_terms))  # robot i's weights
    walks = [Walk(s) for s in team.robots]
    steps = [Steps(team.candidates) for _ in range(R)]
    elig = np.zeros((R, team.n_terms))
    radii = team.radii
    robot_clear = np.full(R, np.inf)  # smallest gap to another robot's disc, clamped at 0
    min_dist = np.inf
    for i, j in pairs(R):
        d = float(np.hypot(*(walks[i].r - walks[j].r)))
        min_dist = min(min_dist, d)
        robot_clear[[i, j]] = np.minimum(robot_clear[[i, j]], max(d - radii[i] - radii[j], 0.0))
    collisions: list[tuple[int, int, int]] = []
    t = 0
    while not all(w.done for w in walks):
        positions = np.array([w.r for w in walks])  # r_j(t): what every robot plans against
        chosen = {}
        for i, walk in enumerate(walks):
            if walk.done:
                continue  # arrived: stays put
            E = team.terms(i, walk.r, walk.v_prev, positions)
            u = None if uniforms is None else float(uniforms[t * R + i])
            k, e = steps[i].choose(E, rows[i], temperature, u)
            elig[i] += e  # Eq. (14) of robot i's own policy
            chosen[i] = k
        for i, k in chosen.items():
            walks[i].step(k)  # simultaneously: all chose against positions
        t += 1
        for i, j in pairs(R):
            if i not in chosen and j not in chosen:
                continue
            d = closest_approach(positions[i], walks[i].r, positions[j], walks[j].r)
            min_dist = min(min_dist, d)
            gap = d - radii[i] - radii[j]
            robot_clear[[i, j]] = np.minimum(robot_clear[[i, j]], max(gap, 0.0))
            if gap <= 0.0:
                collisions.append((i, j, t))
    n_terms = team.n_terms
    episodes = []
    parts = []
    for i, walk in enumerate(walks):
        clear = min(walk.clearance, float(robot_clear[i]))
        Ri, r_time, r_dist = episode_reward(walk.arrival, clear, reward)  # R_dist: obstacles, walls, robots
        parts.append((Ri, r_time, r_dist))
        episodes.append(
            steps[i].episode(
                walk,
                n_terms,
                eligibility=elig[i].copy(),
                cells=np.zeros(walk.t, dtype=np.int64),
                cell_eligibility=elig[i][None].copy(),
                min_clearance=clear,
                R=Ri,
                R_time=r_time,
                R_dist=r_dist,
                weights=rows[i].copy(),
            )
        )
    R_team, R_time, R_dist = combine(parts, team.combine)
    total = elig[0].copy()
    for i in range(1, R):
        total += elig[i]
    return TeamEpisode(
        robots=tuple(episodes),
        names=team.names,
        pair_collisions=tuple(collisions),
        min_robot_distance=min_dist,
        R=R_team,
        R_time=R_time,
        R_dist=R_dist,
        eligibility=total,
        weights=b.copy(),
        robot_eligibility=elig,
    )
