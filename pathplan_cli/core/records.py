"""Episode records as arrays: what learning produces and what a log sink consumes.

An :class:`EpisodeBatch` holds ``n`` consecutive episodes of one run, padded
to ``max_steps``. Learning fills one batch per chunk of episodes; a sink (the
MCAP log) receives it; nothing is allocated per episode, so memory stays flat
in the number of episodes. Rows ``i >= n`` are unused capacity.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

ROBOT_FIELDS = (
    "robot_steps robot_positions robot_velocities robot_collided robot_arrived robot_min_clearance "
    "robot_R robot_R_time robot_R_dist"
).split()
"""The per-robot arrays of a batch, robot ``k`` at ``[:, k]``; for a robot alone, views of the team's."""


@dataclass
class EpisodeBatch:
    """``n`` episodes of ``R >= 1`` robots, row ``i`` = episode ``index[i]`` of the run (0-based).

    The episode's: steps (cap,) int64: N, steps taken (the last arrival, or max_steps);
    positions (cap, S+1, 2) [world units]: ``r_0 .. r_N`` of robot 0 (rows past N
    unused; standing still once it arrived); velocities (cap, S, 2) [world units/step];
    collided (cap, S) bool: on the segment ``r_t -> r_{t+1}`` a robot hit an obstacle
    or another robot (a collision "at time t+1"); arrived (cap,) bool: every robot
    arrived; min_clearance (cap,) [world units]: the smallest over robots; R, R_time,
    R_dist (cap,): the team's (``reward.team``: mean, worst or goal); b_before, b_after (cap, n):
    the weights of robot 0 at its start's cell before and after this episode's update
    (equal inside a batch of ``--batch B > 1`` until its last episode); eligibility
    (cap, n): ``sum_t e_k(t)`` over every robot (Eq. 13-14).

    Per robot ``k`` (:data:`ROBOT_FIELDS`): robot_steps (cap, R), robot_positions (cap, R,
    S+1, 2), robot_velocities (cap, R, S, 2), robot_collided (cap, R, S) with an
    obstacle or wall, robot_arrived, robot_min_clearance (to obstacles, walls and the
    other robots), robot_R, robot_R_time, robot_R_dist (cap, R); pair_collided (cap, P,
    S) for the pairs of :func:`pairs`; min_robot_distance (cap,): the closest two centres
    came (``inf`` for one robot). For a robot alone the per-robot arrays are views of
    the episode's, so one record serves both (``docs/model.md``, section 13).
    """

    index: np.ndarray
    steps: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    collided: np.ndarray
    arrived: np.ndarray
    min_clearance: np.ndarray
    R: np.ndarray
    R_time: np.ndarray
    R_dist: np.ndarray
    b_before: np.ndarray
    b_after: np.ndarray
    eligibility: np.ndarray
    n: int = 0
    robot_steps: np.ndarray = None
    robot_positions: np.ndarray = None
    robot_velocities: np.ndarray = None
    robot_collided: np.ndarray = None
    robot_arrived: np.ndarray = None
    robot_min_clearance: np.ndarray = None
    robot_R: np.ndarray = None
    robot_R_time: np.ndarray = None
    robot_R_dist: np.ndarray = None
    pair_collided: np.ndarray = None
    min_robot_distance: np.ndarray = None

    def __post_init__(self) -> None:
        if self.robot_steps is None:  # a robot alone: its arrays are the episode's
            for name in ROBOT_FIELDS:
                team = getattr(self, name.removeprefix("robot_"))
                setattr(self, name, team.reshape(team.shape[0], 1, *team.shape[1:]))
        if self.pair_collided is None:
            self.pair_collided = np.zeros((self.capacity, 0, self.max_steps), np.bool_)
        if self.min_robot_distance is None:
            self.min_robot_distance = np.full(self.capacity, np.inf)

    @classmethod
    def empty(cls, capacity: int, max_steps: int, n_terms: int = 3, robots: int = 1) -> EpisodeBatch:
        c, s, r = capacity, max_steps, robots
        team = dict(
            index=np.zeros(c, np.int64),
            steps=np.zeros(c, np.int64),
            positions=np.zeros((c, s + 1, 2)),
            velocities=np.zeros((c, s, 2)),
            collided=np.zeros((c, s), np.bool_),
            arrived=np.zeros(c, np.bool_),
            min_clearance=np.zeros(c),
            R=np.zeros(c),
            R_time=np.zeros(c),
            R_dist=np.zeros(c),
            b_before=np.zeros((c, n_terms)),
            b_after=np.zeros((c, n_terms)),
            eligibility=np.zeros((c, n_terms)),
        )
        if robots == 1:
            return cls(**team)
        return cls(
            **team,
            robot_steps=np.zeros((c, r), np.int64),
            robot_positions=np.zeros((c, r, s + 1, 2)),
            robot_velocities=np.zeros((c, r, s, 2)),
            robot_collided=np.zeros((c, r, s), np.bool_),
            robot_arrived=np.zeros((c, r), np.bool_),
            robot_min_clearance=np.zeros((c, r)),
            robot_R=np.zeros((c, r)),
            robot_R_time=np.zeros((c, r)),
            robot_R_dist=np.zeros((c, r)),
            pair_collided=np.zeros((c, len(pairs(r)), s), np.bool_),
            min_robot_distance=np.zeros(c),
        )

    @property
    def robots(self) -> int:
        return self.robot_steps.shape[1]

    @property
    def capacity(self) -> int:
        return len(self.index)

    @property
    def max_steps(self) -> int:
        return self.velocities.shape[1]

    def copy(self) -> EpisodeBatch:
        """A copy of the filled rows only (for a sink that keeps it past the next chunk)."""
        n = self.n
        skip = {"n", *ROBOT_FIELDS} if self.robots == 1 else {"n"}  # a robot alone: views again
        return type(self)(**{f.name: getattr(self, f.name)[:n].copy() for f in fields(self) if f.name not in skip}, n=n)

    def arrival_time(self, i: int) -> int | None:
        return int(self.steps[i]) if self.arrived[i] else None

    def collision_steps(self, i: int) -> list[int]:
        """Times ``t`` (1-based) whose segment ``r_{t-1} -> r_t`` collided."""
        n = int(self.steps[i])
        return (np.flatnonzero(self.collided[i, :n]) + 1).tolist()

    def episode(self, i: int) -> dict:
        """Row ``i`` as plain Python values (the shape of a logged ``/episode`` message)."""
        n = int(self.steps[i])
        return {
            "index": int(self.index[i]),
            "trajectory": self.positions[i, : n + 1].tolist(),
            "velocities": self.velocities[i, :n].tolist(),
            "arrived": bool(self.arrived[i]),
            "arrival_time": self.arrival_time(i),
            "collision_steps": self.collision_steps(i),
            "min_clearance": float(self.min_clearance[i]),
            "R": float(self.R[i]),
            "R_time": float(self.R_time[i]),
            "R_dist": float(self.R_dist[i]),
            "b_before": self.b_before[i].tolist(),
            "b_after": self.b_after[i].tolist(),
            "eligibility": self.eligibility[i].tolist(),
        }


def pairs(robots: int) -> list[tuple[int, int]]:
    """The robot pairs ``(i, j)``, ``i < j``, in the order of :attr:`EpisodeBatch.pair_collided`."""
    return [(i, j) for i in range(robots) for j in range(i + 1, robots)]
