"""ORCA (van den Berg et al.'s RVO2, through ``pyrvo``) on a pathplan world: the baseline a user would pick.

Every robot is an RVO2 agent with its own start, radius and initial velocity, the world's
``v_max`` as its speed limit and a time step of 1 (one planner step). Polygons and boxes are
RVO2 obstacles as they are; a disc is the regular polygon of :data:`DISC_SIDES` sides drawn
around it (it contains the disc); the arena's walls are four boxes just outside it. At every
step a robot that has not arrived prefers the velocity straight to its goal (at most ``v_max``,
and no more than the distance left), plus :data:`PERTURB` of ``v_max`` in a direction drawn
from the episode's uniforms (RVO2's own examples do this to break symmetric deadlocks: it is what makes one
episode differ from another). ORCA's new velocity, cut to ``v_max``, moves the robot through
:meth:`TeamWalk.move <pathplan_cli.core.team_walk.TeamWalk.move>`, so arrival, collisions,
clearance and rewards are those of the paper's planner (``docs/model.md``, sections 6, 7, 13).
An arrived robot stops (speed limit 0) and stays, seen by the others.

The record is the planner's :class:`~pathplan_cli.core.records.EpisodeBatch` (with its robot axis); ORCA has no weights and no policy, so ``b_before`` and
``b_after`` are NaN and ``eligibility`` is 0 (docs/multi-robot.md, "ORCA").
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from pathplan_cli.config import Experiment, World
from pathplan_cli.core.episode import Episode
from pathplan_cli.core.geometry import Geometry
from pathplan_cli.core.records import EpisodeBatch
from pathplan_cli.core.team import TeamEpisode, TeamScene, build_scene, combine
from pathplan_cli.core.team_walk import TeamWalk
from pathplan_cli.errors import PathplanError
from pathplan_cli.learn.reinforce import record

TIME_HORIZON = 5.0
"""[steps] how far ahead ORCA keeps clear of the other robots."""
TIME_HORIZON_OBST = 2.0
"""[steps] how far ahead ORCA keeps clear of obstacles and walls."""
MARGIN = 0.1
"""[world units] ORCA plans with every radius this much larger: it steers to the edge of contact,
and the model counts touching as a collision (``docs/model.md``, section 13)."""
MAX_NEIGHBORS = 10
DISC_SIDES = 16
PERTURB = 0.01
"""The preferred velocity's random perturbation, this fraction of ``v_max`` in a random direction."""
WALL = 10.0
"""[world units] thickness of the wall boxes around the arena."""


RUN_FILE = "orca.json"
"""What a sweep's ORCA point writes last in its run directory: ``{planner, episodes, seed, wall_seconds}``
(a learned run's is ``weights.json``); a directory with it holds a finished ORCA evaluation."""


def require(what: str = "--planner orca"):
    """``pyrvo``, or exit 2 naming ``what`` asked for it and the extra that installs it."""
    try:
        import pyrvo
    except ImportError:
        raise PathplanError(f"{what} needs the optional package pyrvo: pip install 'pathplan[baselines]'") from None
    return pyrvo


def obstacle_polygons(geom: Geometry) -> list[np.ndarray]:
    """Every obstacle as RVO2 takes it: counter-clockwise polygons; discs circumscribed; the walls as boxes."""
    polys = [np.asarray(p, float) for p in geom.polygons]
    k = np.arange(DISC_SIDES) * 2 * np.pi / DISC_SIDES
    for cx, cy, r in geom.circles:
        R = r / np.cos(np.pi / DISC_SIDES)  # the polygon's edges touch the circle from outside
        polys.append(np.stack([cx + R * np.cos(k), cy + R * np.sin(k)], axis=1))
    W, H, t = geom.width, geom.height, WALL
    for x0, y0, x1, y1 in ((-t, -t, W + t, 0), (-t, H, W + t, H + t), (-t, 0, 0, H), (W, 0, W + t, H)):
        polys.append(np.array([(x0, y0), (x1, y0), (x1, y1), (x0, y1)], float))
    return [p if _area(p) > 0 else p[::-1] for p in polys]


def _area(p: np.ndarray) -> float:
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


class Orca:
    """One RVO2 simulator for a world's robots, reset for every episode; called as a chunk runner,
    it fills the planner's batches (and hands each to ``sink``, e.g. ``RunLog.write``)."""

    def __init__(
        self, world: World, experiment: Experiment, sink: Callable[[EpisodeBatch], None] | None = None
    ) -> None:
        pyrvo = require()
        self.sink = sink
        self.planning = build_scene(world, experiment)  # what ``learn.reinforce.run`` takes with this runner
        team = self.planning
        self.scene = team if isinstance(team, TeamScene) else TeamScene.alone(team)
        self.reward = experiment.reward
        self.v_max = float(world.candidates.v_max)
        sim = self.sim = pyrvo.RVOSimulator()
        sim.set_time_step(1.0)
        reach = 2 * self.v_max * TIME_HORIZON + 2 * float(self.scene.radii.max())
        for s, rho in zip(self.scene.robots, self.scene.radii):
            sim.add_agent(
                tuple(s.start), reach, MAX_NEIGHBORS, TIME_HORIZON, TIME_HORIZON_OBST, float(rho) + MARGIN, self.v_max
            )
        for p in obstacle_polygons(self.scene.robots[0].geometry):
            sim.add_obstacle([tuple(v) for v in p.tolist()])
        sim.process_obstacles()

    def episode(self, uniforms: np.ndarray | None = None) -> TeamEpisode:
        """One episode; robot ``i`` at step ``t`` perturbed in the direction ``2 pi u[t * R + i]``
        (the planner's randomness contract), none if ``uniforms`` is None (ORCA's deterministic path)."""
        team, sim, R = self.scene, self.sim, self.scene.size
        walk = TeamWalk(team)
        u = np.zeros((team.max_steps, R)) if uniforms is None else np.asarray(uniforms).reshape(team.max_steps, R)
        m = 0.0 if uniforms is None else PERTURB * self.v_max
        for i, s in enumerate(team.robots):
            sim.set_agent_position(i, tuple(s.start))
            sim.set_agent_velocity(i, tuple(s.v0))
            sim.set_agent_max_speed(i, self.v_max)
        goals = np.array([s.goal for s in team.robots], float)
        while not walk.done:
            live = walk.live
            pref = self._preferred(walk.positions[live], goals[live], u[walk.t, live], m)
            for i in range(R):
                if i not in live:
                    sim.set_agent_max_speed(i, 0.0)
                    sim.set_agent_pref_velocity(i, (0.0, 0.0))
            for i, v in zip(live, pref.tolist()):
                sim.set_agent_pref_velocity(i, tuple(v))
            sim.do_step()
            v = self._cut(np.array([sim.get_agent_velocity(i).to_tuple() for i in live], float).reshape(-1, 2))
            moves = dict(zip(live, v))
            walk.move(moves)
            for i, w in enumerate(walk.walks):
                sim.set_agent_position(i, tuple(w.r))
                sim.set_agent_velocity(i, tuple(moves.get(i, (0.0, 0.0))))
        return self._episode(walk)

    def _preferred(self, r: np.ndarray, goal: np.ndarray, u: np.ndarray, m: float) -> np.ndarray:
        """``(n, 2)``: each robot straight to its goal at ``min(v_max, distance)``, plus ``m`` in the direction ``2 pi u``."""
        d = goal - r
        n = np.hypot(d[:, 0], d[:, 1])
        scale = np.divide(np.minimum(self.v_max, n), n, out=np.zeros_like(n), where=n > 0)
        return d * scale[:, None] + m * np.stack([np.cos(2 * np.pi * u), np.sin(2 * np.pi * u)], axis=1)

    def _cut(self, v: np.ndarray) -> np.ndarray:
        """``(n, 2)`` velocities no longer than ``v_max`` (RVO2 computes in float32)."""
        n = np.hypot(v[:, 0], v[:, 1])
        return np.where((n > self.v_max)[:, None], v * (self.v_max / np.maximum(n, self.v_max))[:, None], v)

    def _episode(self, walk: TeamWalk) -> TeamEpisode:
        m = self.scene.n_terms
        robots, parts = [], []
        for i, w in enumerate(walk.walks):
            parts.append(walk.reward(i, self.reward))
            n = w.t
            nan = np.full(n, np.nan)
            robots.append(
                Episode(
                    positions=np.array(w.positions, float).reshape(n + 1, 2),
                    velocities=np.array(w.velocities, float).reshape(n, 2),
                    terms=np.full((n, m), np.nan),
                    energy=nan,
                    prob=nan,
                    alt_velocity=np.full((n, 2), np.nan),
                    alt_terms=np.full((n, m), np.nan),
                    alt_energy=nan,
                    eligibility=np.zeros(m),
                    cells=np.zeros(n, np.int64),
                    cell_eligibility=np.zeros((1, m)),
                    collision_steps=tuple(w.collisions),
                    arrived=w.arrival is not None,
                    arrival_time=w.arrival,
                    min_clearance=walk.clearance(i),
                    R=parts[-1][0],
                    R_time=parts[-1][1],
                    R_dist=parts[-1][2],
                    weights=np.full(m, np.nan),
                )
            )
        R, R_time, R_dist = combine(parts, self.scene.team_reward, walk.contact)
        return TeamEpisode(
            robots=tuple(robots),
            names=self.scene.names,
            pair_collisions=tuple(walk.pair_collisions),
            min_robot_distance=walk.min_distance,
            R=R,
            R_time=R_time,
            R_dist=R_dist,
            eligibility=np.zeros(m),
            weights=np.full(m, np.nan),
        )

    def __call__(self, scene, experiment: Experiment, state, uniforms: np.ndarray, out: EpisodeBatch) -> None:
        """A chunk runner (``learn.reinforce.ChunkRunner``): ``len(uniforms)`` ORCA episodes into ``out``,
        each perturbed by its row of uniforms; ``state`` only counts them (ORCA has no weights to learn)."""
        out.n = len(uniforms)
        for i, u in enumerate(uniforms):
            out.index[i] = state.episode
            record(out, i, self.episode(u))
            out.b_before[i] = out.b_after[i] = np.nan
            state.episode += 1
        if self.sink is not None:
            self.sink(out)
