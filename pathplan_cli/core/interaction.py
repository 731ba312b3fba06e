"""Terms between robots (the paper's Sect. 5) and the closest approach of two moving robots.

Robot ``i`` at ``r_i`` with candidates ``r' = r_i + v`` (K, 2) is scored against the
other robots' positions ``p_j`` at time ``t`` (``docs/model.md``, section 13):

* repulsion, shaped like ``E_clsn`` (Eq. 5): with the gap ``g(v) = min_j (|r' - p_j| - rho_i - rho_j)``
  between the discs, ``D_rr`` where ``g <= 0``, ``-g^2`` within ``L_rr``, ``-L_rr^2`` beyond;
* attraction: ``sum_j max(0, |r' - p_j| - d_0)^2`` on the distance between centres;
* predictive repulsion (a variant, not in the paper): the same shape with the gap taken as the
  closest approach during the step of robot ``i`` moving ``r_i -> r'`` and robot ``j`` moving
  ``p_j -> p_j + u_j``, ``u_j`` its last velocity (0 once arrived), minus ``rho_i + rho_j``.

Each is one more column of the term matrix, after ``E_clsn``, with its own weight.
"""

from __future__ import annotations

import numpy as np

from pathplan_cli import planar


def repulsion_term(
    r_next: np.ndarray,
    others: np.ndarray,
    gap0: np.ndarray,
    L_rr: float,
    D_rr: float,
    r: np.ndarray | None = None,
    others_next: np.ndarray | None = None,
) -> np.ndarray:
    """``(K,)``: ``D_rr`` where a disc touches another, ``-min(g, L_rr)^2`` otherwise.

    ``r_next`` (K, 2); ``others`` (R-1, 2) the other robots at time t; ``gap0`` (R-1,)
    ``rho_i + rho_j``. With no other robot, ``-L_rr^2`` for every candidate. Predictive: given
    ``r`` (2,) robot i at t and ``others_next`` (R-1, 2) where the others will be, the gap is the
    closest approach of ``r -> r_next`` and ``others -> others_next`` (:func:`closest_approach`)."""
    if len(others) == 0:
        return np.full(len(r_next), -L_rr * L_rr)
    if others_next is None:
        d = np.hypot(r_next[:, None, 0] - others[None, :, 0], r_next[:, None, 1] - others[None, :, 1])
    else:
        # (K, R-1): candidate k against robot j, the contact test's own closest approach
        d = closest_approach(r[:, None, None], r_next.T[:, :, None], others.T[:, None, :], others_next.T[:, None, :])
    g = (d - gap0[None, :]).min(axis=1)
    return np.where(g <= 0.0, D_rr, -(np.minimum(g, L_rr) ** 2))


def attraction_term(r_next: np.ndarray, others: np.ndarray, d_0: float) -> np.ndarray:
    """``(K,)``: ``sum_j max(0, |r' - p_j| - d_0)^2``, 0 while every other robot is within ``d_0``."""
    if len(others) == 0:
        return np.zeros(len(r_next))
    d = np.hypot(r_next[:, None, 0] - others[None, :, 0], r_next[:, None, 1] - others[None, :, 1])
    x = np.maximum(d - d_0, 0.0)
    return (x * x).sum(axis=1)


def closest_approach(a0, a1, b0, b1) -> float:
    """Smallest distance between two points moving linearly over one step, ``a0 -> a1`` and
    ``b0 -> b1`` at once: ``min_{s in [0, 1]} |(a0 - b0) + s((a1 - b1) - (a0 - b0))|``, the
    distance from the origin to the segment of their difference. Points ``(2, n)`` give ``(n,)``."""
    d0x, d0y = a0[0] - b0[0], a0[1] - b0[1]
    d1x, d1y = a1[0] - b1[0], a1[1] - b1[1]
    d = planar.point_segment_distance(0.0, 0.0, d0x, d0y, d1x, d1y)
    return float(d) if np.ndim(d) == 0 else d
