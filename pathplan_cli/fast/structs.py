"""The kernel's inputs and outputs, as named tuples (numba passes them to ``@njit`` code as structs).

Built by :mod:`pathplan_cli.fast.tables` from a :class:`~pathplan_cli.core.objective.Scene`
and an :class:`~pathplan_cli.config.Experiment`; read by :mod:`pathplan_cli.fast.chunk`.
Every field has one type (float fields are always ``float``), so the kernel
compiles once and its cache serves every world.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

LANES = 8
"""Lanes of the minimum over candidates (one AVX-512 register of float64)."""


class Tables(NamedTuple):
    """Lattice tables, flat: lattice point ``(ix, iy)`` at ``ix * ny + iy``."""

    dg: np.ndarray  # |goal - p|
    ec: np.ndarray  # E_clsn(p), Eq. (5)
    dist: np.ndarray  # Dist(p)
    nx: int
    ny: int
    sx: int  # the start's cell
    sy: int


class Candidates(NamedTuple):
    """The K candidate velocities (``scene.candidates`` order: vx ascending, then vy)."""

    vx: np.ndarray  # (K,) velocities
    vy: np.ndarray
    ix: np.ndarray  # (K,) in lattice steps
    iy: np.ndarray
    off: np.ndarray  # (K,) table offset from the window's corner cell (ix - nv, iy)
    col_vx: np.ndarray  # columns of the window: vx, half-height, first k
    col_h: np.ndarray
    col_k0: np.ndarray
    nv: int  # half-width of the window, in lattice steps


class World(NamedTuple):
    """Arena, obstacles and the episode's fixed quantities (world units)."""

    W: float
    H: float
    rho: float  # robot radius
    poly_x: np.ndarray  # all polygon vertices; polygon p is poly_off[p]..poly_off[p+1]-1
    poly_y: np.ndarray
    poly_off: np.ndarray
    circles: np.ndarray  # (c, 3) rows (cx, cy, r)
    start_x: float
    start_y: float
    goal_x: float
    goal_y: float
    v0_x: float
    v0_y: float
    goal_radius: float
    max_steps: int
    D_clsn: float
    dist_start: float  # Dist(r_0)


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


class Cells(NamedTuple):
    """The weight field's layout (:mod:`pathplan_cli.core.field`): ``nx x ny`` cells, cell ``ix * ny + iy``;
    ``start``: the start's cell (whose weights the per-episode record holds); ``elig`` (C, 3) scratch."""

    nx: int
    ny: int
    start: int
    elig: np.ndarray


class State(NamedTuple):
    """The learner's state, mutated in place: ``b, grad`` (C, 3), one row per weight-field cell
    (C = 1: global weights), ``counters`` = (episode, baseline)."""

    b: np.ndarray
    grad: np.ndarray
    counters: np.ndarray


class Outputs(NamedTuple):
    """The arrays of :class:`~pathplan_cli.core.records.EpisodeBatch`, filled row by row."""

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


class Work(NamedTuple):
    """Per-step scratch of K padded to ``KP`` (a multiple of LANES, plus a block of 4)."""

    Eg: np.ndarray  # terms of all K (off-table windows only)
    Es: np.ndarray
    Ec: np.ndarray
    Ev: np.ndarray  # (KP - 4,) E_v, padded with +inf
    ks: np.ndarray  # survivors' indices
    cg: np.ndarray  # survivors' terms, compacted
    cs: np.ndarray
    cc: np.ndarray
    d: np.ndarray  # survivors' E_v - min E_v
    w: np.ndarray  # survivors' weights
    blk: np.ndarray  # (KP // 4,) sums of blocks of 4 weights
    wbits: np.ndarray  # 2^n of the exp, as int64 bits ...
    wscale: np.ndarray  # ... and as float64 (a view of wbits)

    @classmethod
    def empty(cls, K: int) -> Work:
        kp = -(-K // LANES) * LANES + 4
        wbits = np.zeros(kp, np.int64)
        return cls(
            Eg=np.zeros(kp),
            Es=np.zeros(kp),
            Ec=np.zeros(kp),
            Ev=np.full(kp - 4, np.inf),
            ks=np.zeros(kp, np.uint64),
            cg=np.zeros(kp),
            cs=np.zeros(kp),
            cc=np.zeros(kp),
            d=np.zeros(kp),
            w=np.zeros(kp),
            blk=np.zeros(kp // 4),
            wbits=wbits,
            wscale=wbits.view(np.float64),
        )
