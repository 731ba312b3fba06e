"""The discrete velocity set ``V`` searched at every step (Sect. 2, last paragraph).

``V = {(i*s, j*s) : i, j integers, |(i*s, j*s)| <= v_max}``, the zero vector
included, in the order vx ascending, then vy ascending *(choice)*: argmin ties
go to the first candidate in this order.
"""

from __future__ import annotations

import numpy as np

from pathplan_cli.config.limits import check_candidates


def candidate_set(v_max: float, step: float) -> np.ndarray:
    """``(K, 2)`` candidate velocities [world units / step].

    PathplanError before anything is allocated when the ``(2n+1)^2`` lattice would pass
    ``MAX_CANDIDATES`` (a validated world never does; this guards direct callers).
    """
    check_candidates(v_max, step)
    n = int(np.floor(v_max / step + 1e-9))
    i = np.arange(-n, n + 1, dtype=float) * step
    vx, vy = np.meshgrid(i, i, indexing="ij")  # vx-major, vy ascending within
    v = np.stack([vx.ravel(), vy.ravel()], axis=1)
    keep = np.hypot(v[:, 0], v[:, 1]) <= v_max * (1 + 1e-12)
    return v[keep]
