"""Geometry of a world: ``Dist`` (Eq. 5), swept clearance of a segment, collisions.

Obstacles are closed sets: a point on an obstacle's boundary has ``Dist = 0``.
The arena ``[0, W] x [0, H]`` is bounded by walls; a point outside it has
``Dist = 0`` too. With a robot of radius ``rho`` every clearance is measured
from the disc's edge: ``Dist_rho(p) = max(0, Dist(p) - rho)``.

All functions are vectorised over points: ``(n, 2)`` arrays in, ``(n,)`` out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pathplan_cli import planar
from pathplan_cli.config import World, obstacle_outlines


@dataclass(frozen=True)
class Geometry:
    """Walls and obstacles as arrays.

    ``polygons``: tuple of ``(m_i, 2)`` vertex arrays (rectangles included);
    ``circles``: ``(c, 3)`` rows ``(cx, cy, r)``; ``width``, ``height`` [world units].
    """

    width: float
    height: float
    polygons: tuple[np.ndarray, ...]
    circles: np.ndarray
    robot_radius: float = 0.0

    @classmethod
    def from_world(cls, world: World) -> Geometry:
        outlines, circles = obstacle_outlines(world)
        polys = [np.array(v, dtype=float) for v in outlines]
        return cls(
            width=float(world.arena.width),
            height=float(world.arena.height),
            polygons=tuple(polys),
            circles=np.array(circles, dtype=float).reshape(-1, 3),
            robot_radius=float(world.robot_radius),
        )

    # ------------------------------------------------------------------ points
    def dist(self, points: np.ndarray) -> np.ndarray:
        """``Dist(p)`` of Eq. (5) for ``(n, 2)`` points -> ``(n,)``, 0 inside or outside."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        x, y = p[:, 0], p[:, 1]
        d = self._wall_dist(p)
        for poly in self.polygons:
            d = np.minimum(d, polygon_distance(p, poly))
        for cx, cy, r in self.circles:
            d = np.minimum(d, np.maximum(np.hypot(x - cx, y - cy) - r, 0.0))
        return np.maximum(d - self.robot_radius, 0.0)

    # ---------------------------------------------------------------- segments
    def segment_clearance(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Smallest ``Dist`` over every point of the segments ``a[i] -> b[i]``.

        0 when a segment touches or crosses an obstacle or a wall, even if both
        endpoints are clear (a corner cut). ``a``, ``b``: ``(n, 2)`` -> ``(n,)``.
        """
        a = np.asarray(a, dtype=float).reshape(-1, 2)
        b = np.asarray(b, dtype=float).reshape(-1, 2)
        # Distance to the boundary of a convex region is concave along a segment
        # inside it, so the wall clearance is smallest at an endpoint.
        walls = np.minimum(self._wall_dist(a), self._wall_dist(b))
        d = walls
        for poly in self.polygons:
            d = np.minimum(d, segment_polygon_distance(a, b, poly))
        for cx, cy, r in self.circles:
            c = planar.point_segment_distance(cx, cy, a[:, 0], a[:, 1], b[:, 0], b[:, 1])
            d = np.minimum(d, np.maximum(c - r, 0.0))
        return np.maximum(d - self.robot_radius, 0.0)

    def collides(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """True where the segment ``a -> b`` touches or crosses an obstacle or wall."""
        return self.segment_clearance(a, b) <= 0.0

    def _wall_dist(self, p: np.ndarray) -> np.ndarray:
        x, y = p[:, 0], p[:, 1]
        d = np.minimum(np.minimum(x, self.width - x), np.minimum(y, self.height - y))
        return np.maximum(d, 0.0)


# ------------------------------------------------------------- against polygons
def _edges(poly: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Edge ``i`` of ``poly`` runs ``(ax[i], ay[i]) -> (bx[i], by[i])``; each ``(1, m)``, to broadcast against points."""
    b = np.roll(poly, -1, axis=0)
    return poly[None, :, 0], poly[None, :, 1], b[None, :, 0], b[None, :, 1]


BLOCK_CELLS = 1 << 20
"""Point-edge pairs per temporary array (8 MB each): more points are taken in row blocks,
row by row the same arithmetic, so the result is bit for bit the same."""


def _rows(m: int) -> int:
    return max(1, BLOCK_CELLS // max(m, 1))


def polygon_distance(p: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Distance from points ``(n, 2)`` to a closed polygon ``(m, 2)``: 0 inside or on it."""
    rows = _rows(len(poly))
    if len(p) > rows:
        return np.concatenate([polygon_distance(p[i : i + rows], poly) for i in range(0, len(p), rows)])
    ax, ay, bx, by = _edges(poly)
    x, y = p[:, 0], p[:, 1]
    d = planar.point_segment_distance(x[:, None], y[:, None], ax, ay, bx, by).min(axis=1)
    return np.where(planar.point_in_polygon(x, y, poly[:, 0], poly[:, 1]), 0.0, d)


def segment_polygon_distance(a: np.ndarray, b: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Distance from segments ``a[i] -> b[i]`` to a closed polygon: 0 if they meet."""
    rows = _rows(len(poly))
    if len(a) > rows:
        parts = [segment_polygon_distance(a[i : i + rows], b[i : i + rows], poly) for i in range(0, len(a), rows)]
        return np.concatenate(parts)
    ex0, ey0, ex1, ey1 = _edges(poly)
    px, py, qx, qy = a[:, 0, None], a[:, 1, None], b[:, 0, None], b[:, 1, None]
    xs, ys = poly[:, 0], poly[:, 1]
    hit = planar.segments_intersect(px, py, qx, qy, ex0, ey0, ex1, ey1).any(axis=1)
    hit |= planar.point_in_polygon(a[:, 0], a[:, 1], xs, ys) | planar.point_in_polygon(b[:, 0], b[:, 1], xs, ys)
    d = np.minimum.reduce(
        [
            planar.point_segment_distance(px, py, ex0, ey0, ex1, ey1).min(axis=1),
            planar.point_segment_distance(qx, qy, ex0, ey0, ex1, ey1).min(axis=1),
            planar.point_segment_distance(ex0, ey0, px, py, qx, qy).min(axis=1),
        ]
    )
    return np.where(hit, 0.0, d)
