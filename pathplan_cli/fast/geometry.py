"""Compiled segment clearance, mirroring :meth:`pathplan_cli.core.geometry.Geometry.segment_clearance`.

The clearance of a step ``r -> r'`` is ``Dist`` over the segment, not only at
its ends (``d_min`` of the reward, Sect. 4.1; a collision when it is 0). The
orientation and segment-intersection predicates are :mod:`pathplan_cli.planar`'s
own, compiled here: one definition for the reference and the kernel.

One deviation (rounding only): the nearest (point, segment) pair is chosen on
squared distances and only its ``hypot`` is taken; the reference takes the
``hypot`` of every pair, then the minimum. Collisions are decided exactly as
in the reference (closed segments; exact on integer coordinates). An edge whose
bounding box is apart from the step's skips the predicate (it answers False
there but for rounding of a near-zero cross product off integer coordinates):
planar's branch-free form is slower than a short-circuit one.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numba.extending import register_jitable

from pathplan_cli import planar

register_jitable(planar.cross)  # callable from compiled code, as themselves
register_jitable(planar.on_segment)
segments_intersect = njit(cache=True, nogil=True)(planar.segments_intersect)


@njit(cache=True, nogil=True)
def point_segment_offset(px, py, ax, ay, bx, by):
    """``p - proj(p)`` onto the segment ``a -> b``, as :func:`pathplan_cli.core.geometry.point_segment_distance`
    computes it before its ``hypot``."""
    abx = bx - ax
    aby = by - ay
    apx = px - ax
    apy = py - ay
    denom = abx * abx + aby * aby
    t = 0.0
    if denom > 0:
        t = (apx * abx + apy * aby) / denom
    t = min(max(t, 0.0), 1.0)
    return px - (ax + t * abx), py - (ay + t * aby)


@njit(cache=True, nogil=True)
def point_in_polygon(x, y, vx, vy, lo, hi):
    """Scalar :func:`pathplan_cli.core.geometry.point_in_polygon` for vertices ``lo..hi-1``."""
    inside = False
    n = hi - lo
    for i in range(n):
        x0 = vx[lo + i]
        y0 = vy[lo + i]
        j = lo + (i + 1) % n
        x1 = vx[j]
        y1 = vy[j]
        if (y0 > y) != (y1 > y):
            xint = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
            if x < xint:
                inside = not inside
    return inside


@njit(cache=True, nogil=True)
def segment_polygon_distance(ax, ay, bx, by, vx, vy, lo, hi):
    """Scalar :func:`pathplan_cli.core.geometry.segment_polygon_distance`: 0 if they meet."""
    n = hi - lo
    for i in range(n):
        j = lo + (i + 1) % n
        e0x, e0y, e1x, e1y = vx[lo + i], vy[lo + i], vx[j], vy[j]
        # Closed segments whose bounding boxes are apart share no point: skip the predicate.
        if max(ax, bx) < min(e0x, e1x) or max(e0x, e1x) < min(ax, bx):
            continue
        if max(ay, by) < min(e0y, e1y) or max(e0y, e1y) < min(ay, by):
            continue
        if segments_intersect(ax, ay, bx, by, e0x, e0y, e1x, e1y):
            return 0.0
    if point_in_polygon(ax, ay, vx, vy, lo, hi) or point_in_polygon(bx, by, vx, vy, lo, hi):
        return 0.0
    best = np.inf
    bdx = 0.0
    bdy = 0.0
    for i in range(n):
        j = lo + (i + 1) % n
        e0x, e0y, e1x, e1y = vx[lo + i], vy[lo + i], vx[j], vy[j]
        for q in range(3):
            if q == 0:
                dx, dy = point_segment_offset(ax, ay, e0x, e0y, e1x, e1y)
            elif q == 1:
                dx, dy = point_segment_offset(bx, by, e0x, e0y, e1x, e1y)
            else:
                dx, dy = point_segment_offset(e0x, e0y, ax, ay, bx, by)
            d2 = dx * dx + dy * dy
            if d2 < best:
                best, bdx, bdy = d2, dx, dy
    return math.hypot(bdx, bdy)


@njit(cache=True, nogil=True)
def wall_dist(x, y, W, H):
    return max(min(min(x, W - x), min(y, H - y)), 0.0)


@njit(cache=True, nogil=True)
def segment_clearance(ax, ay, bx, by, W, H, rho, vx, vy, poly_off, circles):
    """Clearance of the segment ``a -> b``: ``max(min(walls, polygons, circles) - rho, 0)``.

    The obstacles are the first fields of :class:`~pathplan_cli.fast.structs.World`: ``vx, vy`` all
    polygon vertices, polygon ``p`` being ``poly_off[p]..poly_off[p+1]-1``; ``circles`` (c, 3) rows
    ``(cx, cy, r)``.
    """
    d = min(wall_dist(ax, ay, W, H), wall_dist(bx, by, W, H))
    for p in range(len(poly_off) - 1):
        d = min(d, segment_polygon_distance(ax, ay, bx, by, vx, vy, poly_off[p], poly_off[p + 1]))
    for c in range(circles.shape[0]):
        dx, dy = point_segment_offset(circles[c, 0], circles[c, 1], ax, ay, bx, by)
        d = min(d, max(math.hypot(dx, dy) - circles[c, 2], 0.0))
    return max(d - rho, 0.0)
