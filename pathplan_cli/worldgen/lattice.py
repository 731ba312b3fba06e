"""Is a world solvable? A* over the candidate lattice, independent of the planner.

Nodes are the positions ``start + step * (i, j)`` inside the arena with ``Dist > 0``;
a move is any non-zero candidate velocity; an edge is allowed iff its swept segment
is clear (``Geometry.segment_clearance > EPS``, a hair above 0, so that a grazing
contact that rounding could turn into a collision does not count). The cost is the Euclidean length,
ties broken by fewer steps, so the path found is the shortest lattice path.
:func:`arrival_bound` searches the same lattice by steps: the fewest a robot needs to arrive.
"""

from __future__ import annotations

import dataclasses
import heapq
from dataclasses import dataclass

import numpy as np

from pathplan_cli.config import World
from pathplan_cli.core.candidates import candidate_set
from pathplan_cli.core.geometry import Geometry

EPS = 1e-6  # [world units] the clearance an edge needs


@dataclass(frozen=True)
class LatticePath:
    """``positions``: ``(steps + 1, 2)`` from the start to a node within ``goal_radius`` of the goal."""

    positions: np.ndarray
    length: float
    expanded: int

    @property
    def steps(self) -> int:
        return len(self.positions) - 1


def _nearby(geom: Geometry, boxes: np.ndarray, kinds: np.ndarray, x: float, y: float, r: float) -> Geometry:
    """The obstacles whose bounding box comes within ``r`` of ``(x, y)``, as a smaller Geometry."""
    near = (boxes[:, 0] <= x + r) & (boxes[:, 2] >= x - r) & (boxes[:, 1] <= y + r) & (boxes[:, 3] >= y - r)
    polys = tuple(geom.polygons[k] for k in np.flatnonzero(near & (kinds >= 0)))
    circ = geom.circles[np.flatnonzero(near[kinds < 0])] if len(geom.circles) else geom.circles
    return Geometry(geom.width, geom.height, polys, circ.reshape(-1, 3), geom.robot_radius)


def _boxes(geom: Geometry) -> tuple[np.ndarray, np.ndarray]:
    """Bounding boxes ``(x0, y0, x1, y1)`` of the polygons, then the circles; ``kinds``: polygon index or -1."""
    rows = [(*p.min(axis=0), *p.max(axis=0)) for p in geom.polygons]
    rows += [(cx - r, cy - r, cx + r, cy + r) for cx, cy, r in geom.circles]
    kinds = np.array([*range(len(geom.polygons)), *[-1] * len(geom.circles)], dtype=int)
    return np.array(rows, dtype=float).reshape(-1, 4), kinds


def shortest_path(world: World) -> LatticePath | None:
    """The shortest collision-free lattice path from start to goal, or None if there is none."""
    return _search(world, Geometry.from_world(world), world.start, world.goal, world.goal_radius, EPS, False)


def arrival_bound(world: World, robot: int = 0) -> int | None:
    """The fewest steps in which robot ``robot`` of ``world`` (alone) can arrive without a collision,
    or None if it cannot: the lower bound of every collision-free episode of the paper's planner.

    The lattice search with a cost of one per step and the model's own tests: a node needs
    ``Dist > 0`` and an edge a swept clearance ``> 0`` (``docs/model.md``, section 6).
    """
    r = world.team[robot]
    geom = dataclasses.replace(Geometry.from_world(world), robot_radius=float(r.robot_radius))
    path = _search(world, geom, r.start, r.goal, r.goal_radius, 0.0, True)
    return None if path is None else path.steps


def _search(world: World, geom: Geometry, start, goal, goal_radius: float, eps: float, by_steps: bool):
    """A* from ``start`` to within ``goal_radius`` of ``goal``: by length (ties by fewer steps), or by steps.
    Nodes need ``Dist > eps``, edges a swept clearance ``> eps``."""
    s = float(world.candidates.step)
    sx, sy = map(float, start)
    gx, gy = map(float, goal)
    i0, j0 = -int(np.floor(sx / s)), -int(np.floor(sy / s))
    ni = int(np.floor((geom.width - sx) / s)) - i0 + 1
    nj = int(np.floor((geom.height - sy) / s)) - j0 + 1
    ii, jj = np.meshgrid(np.arange(ni) + i0, np.arange(nj) + j0, indexing="ij")
    xy = np.stack([sx + s * ii.ravel(), sy + s * jj.ravel()], axis=1)  # node k = a * nj + b
    dist = geom.dist(xy)
    free = dist > eps
    v = candidate_set(world.candidates.v_max, s)
    v = v[np.any(v != 0, axis=1)]
    di, dj = np.rint(v / s).astype(int).T
    vlen = np.hypot(v[:, 0], v[:, 1])
    boxes, kinds = _boxes(geom)
    reach = float(world.candidates.v_max)
    at_goal = np.hypot(xy[:, 0] - gx, xy[:, 1] - gy) <= goal_radius
    h = np.maximum(np.hypot(xy[:, 0] - gx, xy[:, 1] - gy) - goal_radius, 0.0)
    cost = vlen
    if by_steps:  # a step covers at most v_max: h / v_max is admissible and consistent
        h, cost = h / reach, np.ones_like(vlen)

    n = len(xy)
    g = np.full(n, np.inf)
    steps = np.full(n, np.iinfo(np.int64).max, dtype=np.int64)
    parent = np.full(n, -1, dtype=np.int64)
    done = np.zeros(n, dtype=bool)
    start = (-i0) * nj + (-j0)
    g[start], steps[start] = 0.0, 0
    heap = [(h[start], 0, start)]
    expanded = 0
    while heap:
        _, k_steps, u = heapq.heappop(heap)
        if done[u]:
            continue
        done[u] = True
        expanded += 1
        if at_goal[u]:
            return LatticePath(_trace(parent, u, xy), float(g[u]), expanded)
        a, b = divmod(u, nj)
        na, nb = a + di, b + dj
        ok = (na >= 0) & (na < ni) & (nb >= 0) & (nb < nj)
        idx = np.where(ok, na * nj + nb, 0)
        ok &= free[idx] & ~done[idx]
        # A segment shorter than the clearance at either end is clear (Dist is 1-Lipschitz);
        # only the others need the exact swept check.
        check = ok & (vlen >= dist[u] - EPS) & (vlen >= dist[idx] - EPS)
        if check.any():
            local = _nearby(geom, boxes, kinds, xy[u, 0], xy[u, 1], reach)
            c = np.flatnonzero(check)
            ends = xy[idx[c]]
            clear = local.segment_clearance(np.broadcast_to(xy[u], ends.shape), ends) > eps
            ok[c[~clear]] = False
        m = np.flatnonzero(ok)
        nbr, new_g = idx[m], g[u] + cost[m]
        new_s = k_steps + 1
        better = (new_g < g[nbr]) | ((new_g == g[nbr]) & (new_s < steps[nbr]))
        for k, gk in zip(nbr[better].tolist(), new_g[better].tolist()):
            g[k], steps[k], parent[k] = gk, new_s, u
            heapq.heappush(heap, (gk + h[k], new_s, k))
    return None


def _trace(parent: np.ndarray, u: int, xy: np.ndarray) -> np.ndarray:
    path = [u]
    while parent[path[-1]] >= 0:
        path.append(int(parent[path[-1]]))
    return xy[path[::-1]]
