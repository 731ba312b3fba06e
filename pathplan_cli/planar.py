"""Plane-geometry predicates, one definition for every caller.

Written on coordinates, not points, with ``&``, ``|``, ``np.minimum`` and
``np.maximum`` only, so that one function serves Python scalars (config
validation), NumPy arrays broadcast against each other (the core's vectorised
geometry) and, compiled by ``numba.njit``, the fast path. No project imports.
"""

from __future__ import annotations

import numpy as np


def cross(ox, oy, ax, ay, bx, by):
    """``(a - o) x (b - o)``: > 0 when ``o -> a -> b`` turns left, 0 when collinear."""
    return (ax - ox) * (by - oy) - (ay - oy) * (bx - ox)


def on_segment(ox, oy, ax, ay, px, py, d):
    """``p`` lies on the closed segment ``o -> a``, given ``d = cross(o, a, p)``."""
    return (
        (d == 0)
        & (np.minimum(ox, ax) <= px)
        & (px <= np.maximum(ox, ax))
        & (np.minimum(oy, ay) <= py)
        & (py <= np.maximum(oy, ay))
    )


def segments_intersect(p1x, p1y, p2x, p2y, q1x, q1y, q2x, q2y):
    """Closed segments ``p1 -> p2`` and ``q1 -> q2`` share a point (crossing, touching or overlapping).

    Exact on integer coordinates: every product is of differences of the inputs.
    """
    d1 = cross(q1x, q1y, q2x, q2y, p1x, p1y)
    d2 = cross(q1x, q1y, q2x, q2y, p2x, p2y)
    d3 = cross(p1x, p1y, p2x, p2y, q1x, q1y)
    d4 = cross(p1x, p1y, p2x, p2y, q2x, q2y)
    proper = (d1 * d2 < 0) & (d3 * d4 < 0)
    return (
        proper
        | on_segment(q1x, q1y, q2x, q2y, p1x, p1y, d1)
        | on_segment(q1x, q1y, q2x, q2y, p2x, p2y, d2)
        | on_segment(p1x, p1y, p2x, p2y, q1x, q1y, d3)
        | on_segment(p1x, p1y, p2x, p2y, q2x, q2y, d4)
    )


def point_segment_distance(px, py, ax, ay, bx, by):
    """Euclidean distance from ``p`` to the closed segment ``a -> b`` (a point where ``a == b``).

    ``t = clip((p - a).(b - a) / |b - a|^2, 0, 1)``, then ``|p - (a + t (b - a))|``.
    Where ``a == b`` the numerator is 0 too, so dividing by 1 instead gives ``t = 0``.
    """
    abx = bx - ax
    aby = by - ay
    denom = abx * abx + aby * aby
    t = ((px - ax) * abx + (py - ay) * aby) / (denom + (denom == 0))
    t = np.minimum(np.maximum(t, 0.0), 1.0)
    return np.hypot(px - (ax + t * abx), py - (ay + t * aby))


def point_in_polygon(px, py, xs, ys):
    """``p`` strictly inside the polygon with vertices ``(xs[i], ys[i])`` (even-odd rule).

    On the boundary the answer may go either way: callers take the boundary
    from the distance, which is 0 there.
    """
    inside = False
    n = len(xs)
    for i in range(n):
        x0, y0 = xs[i], ys[i]
        x1, y1 = xs[(i + 1) % n], ys[(i + 1) % n]
        crosses = (y0 > py) != (y1 > py)
        dy = y1 - y0
        xint = x0 + (py - y0) * (x1 - x0) / (dy + (dy == 0))  # dy == 0 never crosses
        inside = inside ^ (crosses & (px < xint))
    return inside
