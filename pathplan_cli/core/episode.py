"""One robot's walk from start to goal, step by step, and its record (the rollout itself is
:func:`pathplan_cli.core.team.team_rollout`, of which a robot alone is a team of one).

``r_0 = start``, ``r_{t+1} = r_t + v_t``. The episode ends on arrival
(``|r_goal - r_t| <= goal_radius``; arrival time ``N`` = steps taken) or after
``max_steps`` (timeout). A step collides when the segment ``r_t -> r_{t+1}``
touches or crosses an obstacle or wall; the robot carries on, and the
collision is recorded at time ``t + 1`` (``docs/model.md``, "Episode").

Randomness contract: a stochastic episode reads exactly ``max_steps`` uniforms
``u[0..max_steps)`` (step ``t`` uses ``u[t]``), so that ``n`` episodes consume
``rng.random((n, max_steps))`` row by row, whichever code path runs them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pathplan_cli.core.objective import Scene, energy
from pathplan_cli.core.policy import argmin, boltzmann_weights, eligibility, sample


@dataclass(frozen=True)
class Episode:
    """What one rollout did, step by step. N = number of steps taken.

    positions (N+1, 2); velocities (N, 2); terms (N, 3) of the chosen action;
    energy (N,) its ``E_v``; prob (N,) its ``pi`` at the temperature given;
    alt_velocity (N, 2), alt_terms (N, 3), alt_energy (N,): the best other
    candidate; eligibility (3,) ``sum_t e_k(t)``; cells (N,) the weight-field
    cell of ``r_t``; cell_eligibility (C, 3) ``e_k(c)``, the sum over the steps
    taken in cell ``c`` (for global weights, C = 1); collision_steps: times ``t``
    whose segment ``r_{t-1} -> r_t`` collided; min_clearance: smallest ``Dist``
    over the whole path (segments, not only vertices).
    """

    positions: np.ndarray
    velocities: np.ndarray
    terms: np.ndarray
    energy: np.ndarray
    prob: np.ndarray
    alt_velocity: np.ndarray
    alt_terms: np.ndarray
    alt_energy: np.ndarray
    eligibility: np.ndarray
    cells: np.ndarray
    cell_eligibility: np.ndarray
    collision_steps: tuple[int, ...]
    arrived: bool
    arrival_time: int | None
    min_clearance: float
    R: float
    R_time: float
    R_dist: float
    weights: np.ndarray

    @property
    def steps(self) -> int:
        return len(self.velocities)

    def summary(self) -> dict:
        """JSON-ready summary (the ``plan --json`` object)."""
        return {
            "trajectory": self.positions.tolist(),
            "velocities": self.velocities.tolist(),
            "arrived": self.arrived,
            "arrival_time": self.arrival_time,
            "steps": self.steps,
            "collision_steps": list(self.collision_steps),
            "min_clearance": self.min_clearance,
            "R": self.R,
            "R_time": self.R_time,
            "R_dist": self.R_dist,
            "weights": self.weights.tolist(),
            "eligibility": self.eligibility.tolist(),
        }


class Walk:
    """The state of one episode as it unfolds: the one definition of a step.

    ``r`` (2,) = ``r_t``, ``v_prev`` (2,) = ``v_{t-1}``, ``t`` steps taken;
    ``positions`` ``r_0 .. r_t``, ``velocities``, ``collisions`` (times, as in
    :class:`Episode`), ``clearance`` (smallest ``Dist`` so far), ``arrival``.
    :func:`~pathplan_cli.core.team.team_rollout` (one per robot) and the Gymnasium
    environment (:mod:`pathplan_cli.env`) drive it.
    """

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        self.r = scene.start.copy()
        self.v_prev = scene.v0.copy()
        self.t = 0
        self.positions: list[np.ndarray] = [self.r.copy()]
        self.velocities: list[np.ndarray] = []
        self.collisions: list[int] = []
        self.clearance = float(scene.geometry.dist(self.r[None])[0])
        self.arrival: int | None = 0 if self.at_goal() else None

    def at_goal(self) -> bool:
        return bool(np.hypot(*(self.scene.goal - self.r)) <= self.scene.goal_radius)

    @property
    def done(self) -> bool:
        """Arrived, or ``max_steps`` taken (timeout)."""
        return self.arrival is not None or self.t >= self.scene.max_steps

    def terms(self) -> np.ndarray:
        """``(K, 3)`` term matrix of every candidate at this state."""
        return self.scene.terms(self.r, self.v_prev)

    def step(self, i: int) -> bool:
        """Move with candidate ``i``: ``r_{t+1} = r_t + v``. True if the segment collided."""
        return self.move(self.scene.candidates[i])

    def move(self, v: np.ndarray, seg: float | None = None) -> bool:
        """Move with any velocity ``v`` (2,) (a baseline's, off the candidate set). True if it collided.
        ``seg``: the segment's swept clearance if the caller computed it (a team's, for every robot at once)."""
        r_next = self.r + v
        if seg is None:
            seg = float(self.scene.geometry.segment_clearance(self.r[None], r_next[None])[0])
        self.clearance = min(self.clearance, seg)
        self.t += 1
        if seg <= 0.0:
            self.collisions.append(self.t)
        self.positions.append(r_next)
        self.velocities.append(v)
        self.r, self.v_prev = r_next, v
        if self.at_goal():
            self.arrival = self.t
        return seg <= 0.0


class Steps:
    """What an episode records at each step besides the walk itself: the chosen candidate's
    terms, ``E_v`` and ``pi``, and the best other candidate's velocity, terms and ``E_v``.
    :func:`~pathplan_cli.core.team.team_rollout` keeps one per robot."""

    def __init__(self, candidates: np.ndarray) -> None:
        self.candidates = candidates
        self.terms: list[np.ndarray] = []
        self.energy: list[float] = []
        self.prob: list[float] = []
        self.alt_v: list[np.ndarray] = []
        self.alt_t: list[np.ndarray] = []
        self.alt_e: list[float] = []

    def choose(self, E: np.ndarray, b: np.ndarray, temperature: float, u: float | None) -> tuple[int, np.ndarray]:
        """The candidate taken at term matrix ``E`` (K, n) with weights ``b``: the argmin
        (``u is None``) or a Boltzmann draw with uniform ``u`` (Eq. 1, 7); and its
        eligibility ``e_k(t)`` (Eq. 14), both recorded."""
        e_v = energy(E, b)  # Eq. (1)
        w = boltzmann_weights(e_v, temperature)  # Eq. (7), unnormalised
        p = w / w.sum()
        i = argmin(e_v) if u is None else sample(w, u)
        e = eligibility(E, p, i, temperature)  # Eq. (14)
        others = e_v.copy()
        others[i] = np.inf
        j = argmin(others)
        self.terms.append(E[i])
        self.energy.append(e_v[i])
        self.prob.append(p[i])
        self.alt_v.append(self.candidates[j])
        self.alt_t.append(E[j])
        self.alt_e.append(e_v[j])
        return i, e

    def episode(self, walk: Walk, n_terms: int, **outcome) -> Episode:
        """The :class:`Episode` of ``walk`` with these steps; ``outcome``: its remaining fields
        (eligibility, cells, cell_eligibility, min_clearance, R, R_time, R_dist, weights)."""

        def arr(x: list, shape: tuple[int, ...]) -> np.ndarray:
            return np.array(x, dtype=float).reshape(shape)

        n = walk.t
        return Episode(
            positions=arr(walk.positions, (n + 1, 2)),
            velocities=arr(walk.velocities, (n, 2)),
            terms=arr(self.terms, (n, n_terms)),
            energy=arr(self.energy, (n,)),
            prob=arr(self.prob, (n,)),
            alt_velocity=arr(self.alt_v, (n, 2)),
            alt_terms=arr(self.alt_t, (n, n_terms)),
            alt_energy=arr(self.alt_e, (n,)),
            collision_steps=tuple(walk.collisions),
            arrived=walk.arrival is not None,
            arrival_time=walk.arrival,
            **outcome,
        )
