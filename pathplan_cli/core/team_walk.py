"""The state of one team episode as it unfolds: the team's step, whoever chooses.

Every robot is a :class:`~pathplan_cli.core.episode.Walk`; its term matrix is
:meth:`TeamScene.terms <pathplan_cli.core.team.TeamScene.terms>` against the others'
positions at ``t``; the robots that have not arrived move at once, an arrived one stays put,
and every pair that moved is checked with :func:`~pathplan_cli.core.interaction.closest_approach`
(``docs/model.md``, section 13). :func:`~pathplan_cli.core.team.team_rollout` drives one with the
planner's choices; the PettingZoo and Gymnasium environments (:mod:`pathplan_cli.env`) with an agent's.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from pathplan_cli.config import Reward
from pathplan_cli.core.episode import Walk
from pathplan_cli.core.interaction import closest_approach
from pathplan_cli.core.records import pairs
from pathplan_cli.core.reward import episode_reward


class TeamWalk:
    """``walks`` (one :class:`Walk` per robot of ``team``, a ``TeamScene``), ``t`` team steps
    taken, ``pair_collisions`` ``(i, j, t)``, ``min_distance`` (closest two centres came) and
    ``robot_gap`` (R,): each robot's smallest gap to another disc, clamped at 0."""

    def __init__(self, team) -> None:
        self.team = team
        self.walks = [Walk(s) for s in team.robots]
        self.t = 0
        self.pair_collisions: list[tuple[int, int, int]] = []
        self.robot_gap = np.full(team.size, np.inf)
        self.min_distance = np.inf
        for i, j in pairs(team.size):
            d = float(np.hypot(*(self.walks[i].r - self.walks[j].r)))
            self._contact(i, j, d)

    @property
    def done(self) -> bool:
        """Every robot arrived, or ``max_steps`` taken."""
        return all(w.done for w in self.walks)

    @property
    def positions(self) -> np.ndarray:
        """``(R, 2)``: every robot's ``r_i(t)``, what each plans against."""
        return np.array([w.r for w in self.walks])

    @property
    def predicted(self) -> np.ndarray:
        """``(R, 2)``: the step each robot takes if it keeps its last velocity ``v_i(t-1)`` (``v_0`` at
        ``t = 0``); 0 for one that is done, which stands still (the predictive repulsion's)."""
        return np.array([np.zeros(2) if w.done else w.v_prev for w in self.walks], dtype=float)

    def terms(self, i: int) -> np.ndarray:
        """Robot ``i``'s ``(K, 3 + m)`` term matrix at this state."""
        w = self.walks[i]
        return self.team.terms(i, w.r, w.v_prev, self.positions, self.predicted if self.team.predict else None)

    def step(self, chosen: dict[int, int]) -> dict[int, bool]:
        """Move every robot ``i`` in ``chosen`` (all not done, and only those) by its candidate
        ``chosen[i]``, at once; record the robot-robot contacts. Returns each mover's obstacle collision."""
        return self.move({i: self.team.candidates[k] for i, k in chosen.items()})

    def move(self, velocities: dict[int, np.ndarray]) -> dict[int, bool]:
        """:meth:`step` with any velocities ``velocities[i]`` (2,) (a baseline's, off the candidate set).
        Every mover's swept clearance is one geometry call and every pair's closest approach one
        array expression, the same arithmetic row by row as one robot's or one pair's alone."""
        chosen = velocities
        if set(chosen) != {i for i, w in enumerate(self.walks) if not w.done}:
            raise ValueError(f"robots {sorted(chosen)} chosen, robots not done: {self.live}")
        positions = self.positions
        movers = list(chosen)
        hit = {}
        if movers:
            v = np.array([chosen[i] for i in movers], dtype=float).reshape(-1, 2)
            seg = self._clearances(movers, positions[movers], positions[movers] + v)
            hit = {i: self.walks[i].move(chosen[i], float(s)) for i, s in zip(movers, seg)}
        self.t += 1
        ij = np.array([(i, j) for i, j in pairs(self.team.size) if i in chosen or j in chosen], dtype=int)
        if len(ij):
            after = self.positions
            i, j = ij[:, 0], ij[:, 1]
            d = closest_approach(positions[i].T, after[i].T, positions[j].T, after[j].T)
            self.pair_collisions += [(a, b, self.t) for a, b in ij[self._contact(i, j, d)].tolist()]
        return hit

    def _clearances(self, movers: list[int], a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """``(n,)``: each mover's ``Geometry.segment_clearance`` of ``a[k] -> b[k]``, one call for all
        (the robots share one world, ``TeamScene``; each radius is taken off after, as a robot's own geometry does)."""
        g = self.walks[0].scene.geometry
        bare = dataclasses.replace(g, robot_radius=0.0).segment_clearance(a, b)
        rho = np.array([self.walks[i].scene.geometry.robot_radius for i in movers])
        return np.maximum(bare - rho, 0.0)

    @property
    def live(self) -> list[int]:
        return [i for i, w in enumerate(self.walks) if not w.done]

    def _contact(self, i, j, d):
        """Pairs ``(i[k], j[k])`` at distance ``d[k]`` (or one pair, scalars): the closest distance and each
        robot's gap updated; True where the discs touch."""
        d = np.asarray(d, dtype=float)
        self.min_distance = min(self.min_distance, float(d.min()))
        gap = d - self.team.radii[i] - self.team.radii[j]
        np.minimum.at(self.robot_gap, i, np.maximum(gap, 0.0))
        np.minimum.at(self.robot_gap, j, np.maximum(gap, 0.0))
        return gap <= 0.0

    def clearance(self, i: int) -> float:
        """What robot ``i``'s ``R_dist`` scores: its swept clearance to obstacles and walls, or its gap to a robot."""
        return min(self.walks[i].clearance, float(self.robot_gap[i]))

    @property
    def contact(self) -> bool:
        """Any robot-robot contact so far (starts cannot touch: the world refuses them)."""
        return bool(self.pair_collisions)

    def reward(self, i: int, reward: Reward) -> tuple[float, float, float]:
        """Robot ``i``'s ``(R_i, R_time, R_dist)`` for the episode so far (section 13); under ``reward.team:
        goal`` its ``R_dist`` scores obstacles and walls only (the contacts are :func:`combine`'s)."""
        goal = self.team.team_reward == "goal"
        return episode_reward(self.walks[i].arrival, self.walks[i].clearance if goal else self.clearance(i), reward)
