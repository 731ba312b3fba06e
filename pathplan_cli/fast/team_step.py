"""Pieces of one team step for :mod:`pathplan_cli.fast.team`: table lookups at a robot's offset,
the interaction columns (:mod:`pathplan_cli.core.interaction`) and the update (Eq. 16)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def lookup_at(dg, ec, lo, nx, ny, jx, jy, x, y, gx, gy, D_clsn):
    """:func:`pathplan_cli.fast.step.lookup` in the robot's table at offset ``lo`` of the flat tables."""
    if 0 <= jx < nx and 0 <= jy < ny:
        return dg[lo + jx * ny + jy], ec[lo + jx * ny + jy]
    return math.hypot(gx - x, gy - y), D_clsn


@njit(cache=True, nogil=True)
def dist_at_(dist, lo, nx, ny, jx, jy):
    """:func:`pathplan_cli.fast.step.dist_at` in the robot's table at offset ``lo``."""
    if 0 <= jx < nx and 0 <= jy < ny:
        return dist[lo + jx * ny + jy]
    return 0.0


@njit(cache=True, nogil=True)
def team_update(lp, b, grad, counters, R, el):
    """:func:`pathplan_cli.learn.reinforce.apply_update` for weights ``(rows, 3 + m)``: one shared row, or
    one per robot, row ``r`` accumulating ``el[r]``."""
    episode = int(counters[0])
    baseline = counters[1]
    adv = R
    if lp.baseline > 0:
        adv = R - baseline
        rate = max(1.0 / (episode + 1), 1.0 / lp.baseline)
        baseline += rate * (R - baseline)
    rows, nt = b.shape
    for r in range(rows):
        for k in range(nt):
            grad[r, k] += adv * el[r, k]
    episode += 1
    if episode % lp.batch == 0:
        for r in range(rows):
            for k in range(nt):
                b[r, k] += lp.epsilon * grad[r, k]  # Eq. (16)
                grad[r, k] = 0.0
                if lp.clip:
                    b[r, k] = max(b[r, k], 0.0)
    counters[0] = episode
    counters[1] = baseline


@njit(cache=True, nogil=True)
def interaction(i, rx, ry, px, py, rho, inter, cvx, cvy, Erep, Eatt):
    """Repulsion and attraction (:mod:`pathplan_cli.core.interaction`) of robot ``i``'s K candidates
    against the others at ``(px, py)``, into ``Erep``, ``Eatt``."""
    R = len(px)
    has_att = inter[3] > 0
    L_rr, D_rr, d_0 = inter[1], inter[2], inter[4]
    for k in range(len(cvx)):
        nx_ = rx + cvx[k]
        ny_ = ry + cvy[k]
        g = np.inf
        a = 0.0
        for j in range(R):
            if j == i:
                continue
            dx = nx_ - px[j]
            dy = ny_ - py[j]
            reach = L_rr + (rho[i] + rho[j])
            # hypot (the reference's) only where the gap may be within L_rr, or for the attraction:
            # beyond, the repulsion is -L_rr^2 whatever the rounding (a margin of 1e-9 relative)
            if has_att or dx * dx + dy * dy <= reach * reach * (1.0 + 1e-9):
                d = math.hypot(dx, dy)
                g = min(g, d - (rho[i] + rho[j]))
                x = max(d - d_0, 0.0)
                a += x * x
            else:
                g = min(g, reach + 1.0)
        if g == np.inf:
            Erep[k] = -L_rr * L_rr
        else:
            Erep[k] = D_rr if g <= 0.0 else -(min(g, L_rr) * min(g, L_rr))
        Eatt[k] = a
