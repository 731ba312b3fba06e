"""Every size and magnitude a user controls, bounded in one place.

Each limit is far above what the paper's experiment needs and low enough that
nothing the limits allow can exhaust memory or overflow float64 before the
work the user asked for starts. ``docs/limits.md`` gives the reason for each
and derives the numeric ones. The models (``config/models.py``,
``config/experiment.py``), the reader (``config/load.py``) and the candidate
set (``core/candidates.py``) apply them.
"""

from __future__ import annotations

import math

from pathplan_cli.errors import PathplanError

# ------------------------------------------------------------------ files
MAX_FILE_BYTES = 1 << 20
"""A world or experiment file: at most 1 MiB (the bundled ones are < 2 KB)."""

MAX_YAML_NODES = 1_000_000
"""YAML nodes of one file with every alias expanded (an alias counts as the
nodes it stands for). Without aliases 1 MiB holds at most ~530,000 nodes, so
only alias expansion ("billion laughs") can reach this."""

MAX_YAML_DEPTH = 64
"""Nesting of YAML collections (the files need 5); deeper would exhaust the
recursive composer's stack."""

# ------------------------------------------------------------------ world
MAX_LENGTH = 1e6
"""Every length and speed of a world, in magnitude [world units, per step]:
coordinates, arena sides, radii, ``v_max``, ``initial_velocity``, ``L``."""

MAX_CANDIDATES = 1_000_000
"""Velocities of the lattice square ``(2n+1)^2``, ``n = floor(v_max/step)``,
built before the disc ``|v| <= v_max`` is cut from it (the paper's: 961)."""

MAX_OBSTACLES = 1_000
"""Obstacles of one world; every step loops over them."""

MAX_POLYGON_VERTICES = 1_000
"""Vertices of one polygon (its simplicity check is quadratic in them)."""

MAX_TOTAL_VERTICES = 10_000
"""Vertices of all polygons and rectangles (4 each) of one world."""

MAX_ROBOTS = 16
"""Robots of one team (``robots``): every step computes the distances of every pair,
and each robot's candidates against every other robot (R^2 K per step)."""

MAX_STEPS = 100_000
"""``max_steps``: one episode's length [steps]."""

# -------------------------------------------------------------- experiment
MAX_WEIGHT = 1e6
"""``|b_k|`` of the initial weights, and the reward weights ``c1``, ``c2``."""

MAX_CONSTANT = 1e12
"""``|D_clsn|`` and the trapezoids' ``alpha..delta``."""

MIN_TEMPERATURE = 1e-6
"""Smallest Boltzmann temperature ``T`` (``--deterministic`` is the T -> 0 limit)."""

MAX_TEMPERATURE = 1e12
"""Largest ``T``; beyond it every candidate is equally likely anyway."""

MAX_EPSILON = 1e3
"""Largest learning rate."""

MAX_EPISODES = 1_000_000_000
"""``learning.episodes`` (and ``baseline``): about 15 h at the compiled loop's
rate; the per-episode log of 10^9 episodes is already hundreds of GB."""

MAX_EVALUATE_EPISODES = 100_000_000
"""``evaluate -n``: stochastic episodes per weight vector, about 1.5 h each at the
compiled loop's rate (``evaluate`` has no progress bar); its statistics are
accumulated chunk by chunk, so memory does not grow with ``n``."""

MAX_SWEEP_RUNS = 10_000
"""Runs of one sweep (worlds x the combinations of ``grid`` and ``zip``), counted
before any is built: every run's experiment is validated (about 1 ms each) and
gets a run directory and a log of its own (at least ~13 kB)."""

MAX_BATCH_STEPS = 10_000_000
"""``learning.batch * max_steps``: one batch's episodes are held in memory
(about 41 bytes per step, so at most ~400 MB)."""

MAX_FIELD_CELLS = 64
"""Cells of a weight field along x and along y (``objective.weight_field.cells``): at most
64 x 64 = 4,096 weight vectors, each needing visits to learn at all."""

MAX_SEED = 2**63 - 1
"""``learning.seed``: stored as a signed 64-bit integer."""

# ------------------------------------------------------------------ text
MAX_NAME_CHARS = 200
"""``name`` of a world or an experiment (used in titles and directory names)."""

MAX_DESCRIPTION_CHARS = 10_000
"""``description`` of a world or an experiment."""


def lattice_size(v_max: float, step: float) -> float:
    """``(2n+1)^2`` with ``n = floor(v_max/step)``, as a float (``inf`` when the ratio overflows)."""
    ratio = v_max / step
    if not math.isfinite(ratio):
        return math.inf
    n = math.floor(ratio + 1e-9)
    return float(2 * n + 1) ** 2


def candidates_problem(v_max: float, step: float) -> str | None:
    """Why the lattice of ``v_max``/``step`` is too large (over :data:`MAX_CANDIDATES`), or ``None``."""
    size = lattice_size(v_max, step)
    if size <= MAX_CANDIDATES:
        return None
    ratio = v_max / step
    return (
        f"v_max/step = {ratio:.6g} gives about {math.pi * ratio * ratio:.2g} candidate velocities "
        f"(a lattice of {size:.2g}), more than the limit of {MAX_CANDIDATES:,}; "
        "use a larger step or a smaller v_max"
    )


def check_candidates(v_max: float, step: float) -> None:
    """PathplanError naming ``candidates`` unless the lattice is within :data:`MAX_CANDIDATES`."""
    problem = candidates_problem(v_max, step)
    if problem:
        raise PathplanError(f"`candidates`: {problem}")


def check_batch(batch: int, max_steps: int) -> None:
    """PathplanError unless ``batch * max_steps`` is at most :data:`MAX_BATCH_STEPS`."""
    if batch * max_steps > MAX_BATCH_STEPS:
        raise PathplanError(
            f"`learning.batch` x `max_steps` = {batch:,} x {max_steps:,} = {batch * max_steps:,} steps held "
            f"in memory at once, more than the limit of {MAX_BATCH_STEPS:,}; use a smaller batch"
        )
