"""The kernel's inputs and outputs, as named tuples (numba passes them to ``@njit`` code as structs).

Built by :mod:`pathplan_cli.fast.tables` from a :class:`~pathplan_cli.core.team.TeamScene`
and an :class:`~pathplan_cli.config.Experiment`; read by :mod:`pathplan_cli.fast.loop`.
Every field has one type (float fields are always ``float``), so the kernel
compiles once and its cache serves every world.
"""

from __future__ import annotations

from dataclasses import fields
from typing import NamedTuple

import numpy as np

from pathplan_cli.core.records import EpisodeBatch

TEAM_REWARDS = ("mean", "worst", "goal")
"""``reward.team``, by its code in :class:`Arena` ``team_reward`` (section 13 of docs/model.md)."""
WORST, GOAL = TEAM_REWARDS.index("worst"), TEAM_REWARDS.index("goal")

LANES = 8
"""Lanes of the minimum over candidates (one AVX-512 register of float64)."""


class Robots(NamedTuple):
    """Every robot's lattice tables and constants, robot ``i`` at row ``i``. The tables are flat:
    robot ``i``'s at ``table_start[i]..table_start[i+1]``, its lattice point ``(ix, iy)`` at
    ``table_start[i] + ix * ny[i] + iy``."""

    goal_dist: np.ndarray  # |goal - p|
    E_clsn: np.ndarray  # E_clsn(p), Eq. (5)
    dist: np.ndarray  # Dist(p)
    table_start: np.ndarray  # (R + 1,) int64
    nx: np.ndarray  # (R,) int64
    ny: np.ndarray
    start_ix: np.ndarray  # the start's lattice point
    start_iy: np.ndarray
    start: np.ndarray  # (R, 2)
    goal: np.ndarray  # (R, 2)
    v0: np.ndarray  # (R, 2)
    goal_radius: np.ndarray  # (R,)
    rho: np.ndarray  # (R,) robot radius
    dist_start: np.ndarray  # (R,) Dist(r_0)
    ec_lo: np.ndarray  # (R,) the least and largest E_clsn of the table
    ec_hi: np.ndarray


class Candidates(NamedTuple):
    """The K candidate velocities (``scene.candidates`` order: vx ascending, then vy)."""

    vx: np.ndarray  # (K,) velocities
    vy: np.ndarray
    ix: np.ndarray  # (K,) in lattice steps
    iy: np.ndarray
    col_vx: np.ndarray  # columns of the window: vx, half-height, first k
    col_h: np.ndarray
    col_k0: np.ndarray
    nv: int  # half-width of the window, in lattice steps
    step: float  # the lattice spacing s (world units)
    v_max: float  # the largest |v| (world units per step)
    col_q0: np.ndarray  # (columns + 1,) column c's blocks (fast.bounds) are col_q0[c]..col_q0[c+1]-1;
    blk_c: np.ndarray  # per block: its column, offset of its first candidate in the column, number of candidates,
    blk_j: np.ndarray
    blk_n: np.ndarray
    blk_vx: np.ndarray  # vx, and vy of its first and last candidate
    blk_ya: np.ndarray
    blk_yb: np.ndarray


class Arena(NamedTuple):
    """Arena, obstacles and the episode's fixed quantities (world units)."""

    W: float
    H: float
    poly_x: np.ndarray  # all polygon vertices; polygon p is poly_off[p]..poly_off[p+1]-1
    poly_y: np.ndarray
    poly_off: np.ndarray
    circles: np.ndarray  # (c, 3) rows (cx, cy, r)
    max_steps: int
    D_clsn: float
    inter: np.ndarray  # (6,): has_rep, L_rr, D_rr, has_att, d_0, predict (the interaction terms)
    team_reward: int  # the team's reward: TEAM_REWARDS.index(reward.team)


class Selector(NamedTuple):
    """Which weight row a robot step uses (:meth:`pathplan_cli.core.team.TeamScene.rows`): robot ``i``'s
    own rows if ``per_robot``, and the cell of a step field of ``nx x ny`` cells over ``W x H``."""

    per_robot: bool
    nx: int
    ny: int
    W: float
    H: float


class RewardParams(NamedTuple):
    """Sect. 4.1: ``R = c1 * A(N; time) + c2 * A(d_min; dist)``."""

    c1: float
    c2: float
    time_alpha: float
    time_beta: float
    time_gamma: float
    time_delta: float
    dist_alpha: float
    dist_beta: float
    dist_gamma: float
    dist_delta: float


class Learning(NamedTuple):
    """Policy temperature and the REINFORCE constants (Eq. 16 and its variants)."""

    T: float
    epsilon: float
    batch: int
    baseline: int
    clip: bool


class Model(NamedTuple):
    """Everything fixed for a run's episodes: one parameter structure for the loop."""

    robots: Robots
    cand: Candidates
    arena: Arena
    selector: Selector
    reward: RewardParams
    learning: Learning


class State(NamedTuple):
    """The learner's state, mutated in place: ``b, grad`` (robot rows * cells, terms), one row per
    weight row of :class:`Selector`; ``counters`` = (episode, baseline)."""

    b: np.ndarray
    grad: np.ndarray
    counters: np.ndarray


Outputs = NamedTuple("Outputs", [(f.name, np.ndarray) for f in fields(EpisodeBatch) if f.name != "n"])
"""The arrays of :class:`~pathplan_cli.core.records.EpisodeBatch`, by name, filled row by row (for a robot
alone the per-robot arrays are views of the episode's)."""


class Work(NamedTuple):
    """Per-step scratch of K padded to ``KP`` (a multiple of LANES, plus a block of 4)."""

    Eg: np.ndarray  # goal and collision terms of all K (E_smth is recomputed)
    Ec: np.ndarray
    Ev: np.ndarray  # (KP - 4,) E_v, padded with +inf
    surv: np.ndarray  # the survivors' candidate indices, then 4 of padding
    dE: np.ndarray  # the survivors' E_v - min E_v
    weight: np.ndarray  # the survivors' Boltzmann weights
    block_sums: np.ndarray  # (KP // 4,) sums of blocks of 4 weights
    exp_bits: np.ndarray  # 2^n of the exp, as int64 bits ...
    exp_scale: np.ndarray  # ... and as float64 (a view of exp_bits)
    Erep: np.ndarray  # interaction columns of all K
    Eatt: np.ndarray
    bound: np.ndarray  # (K,) a lower bound of E_v per block of candidates (fast.bounds)
    run_k: np.ndarray  # (K,) runs of candidates evaluated (fast.bounds): first k, length
    run_n: np.ndarray

    @classmethod
    def empty(cls, K: int) -> Work:
        kp = -(-K // LANES) * LANES + 4
        exp_bits = np.zeros(kp, np.int64)
        return cls(
            Eg=np.zeros(kp),
            Ec=np.zeros(kp),
            Ev=np.full(kp - 4, np.inf),
            surv=np.zeros(kp, np.uint64),
            dE=np.zeros(kp),
            weight=np.zeros(kp),
            block_sums=np.zeros(kp // 4),
            exp_bits=exp_bits,
            exp_scale=exp_bits.view(np.float64),
            Erep=np.zeros(kp),
            Eatt=np.zeros(kp),
            bound=np.zeros(kp),
            run_k=np.zeros(kp, np.int64),
            run_n=np.zeros(kp, np.int64),
        )
