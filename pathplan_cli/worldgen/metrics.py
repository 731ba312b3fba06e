"""Difficulty metrics of a world, after BARN's (clearance, tortuosity, density, dispersion).

Per world: the shortest lattice path's length, steps, tortuosity (length over the
straight distance) and clearance (the minimum over its swept segments, the mean over
points every half unit along it); the covered fraction of the arena and how unevenly
the cover is spread (the standard deviation of the covered fraction over 10 x 10
blocks); the mean clearance of the free cells. ``rank`` combines them over a batch.
"""

from __future__ import annotations

import numpy as np

from pathplan_cli.config import World
from pathplan_cli.core.geometry import Geometry
from pathplan_cli.worldgen.lattice import LatticePath

BLOCK = 10  # [cells] side of the blocks of the dispersion
# metric -> +1 if a larger value is harder, -1 if easier
HARDER = {"path_min_clearance": -1, "path_mean_clearance": -1, "tortuosity": +1, "density": +1}


def metrics(world: World, path: LatticePath) -> dict[str, float]:
    """The difficulty metrics of ``world`` with its shortest lattice path."""
    geom = Geometry.from_world(world)
    p = path.positions
    seg = geom.segment_clearance(p[:-1], p[1:]) if path.steps else geom.dist(p)
    straight = float(np.hypot(*(p[-1] - p[0])))
    W, H = int(np.ceil(world.arena.width)), int(np.ceil(world.arena.height))
    x, y = np.meshgrid(np.arange(W) + 0.5, np.arange(H) + 0.5, indexing="ij")
    d = geom.dist(np.stack([x.ravel(), y.ravel()], axis=1)).reshape(W, H)
    occupied = d <= 0
    bw, bh = W // BLOCK, H // BLOCK
    blocks = occupied[: bw * BLOCK, : bh * BLOCK].reshape(bw, BLOCK, bh, BLOCK).mean(axis=(1, 3))
    return {
        "path_length": path.length,
        "path_steps": path.steps,
        "straight_distance": straight,
        "tortuosity": path.length / straight if straight > 0 else 1.0,
        "path_min_clearance": float(seg.min()),
        "path_mean_clearance": float(geom.dist(_along(p)).mean()),
        "density": float(occupied.mean()),
        "dispersion": float(blocks.std()) if blocks.size else 0.0,
        "free_clearance_mean": float(d[~occupied].mean()),
    }


def _along(p: np.ndarray, every: float = 0.5) -> np.ndarray:
    """Points every ``every`` units along the polyline ``p`` (its vertices included)."""
    pts = [p[:1]]
    for a, b in zip(p[:-1], p[1:]):
        n = max(1, int(np.ceil(np.hypot(*(b - a)) / every)))
        t = np.arange(1, n + 1)[:, None] / n
        pts.append(a + t * (b - a))
    return np.concatenate(pts)


def rank(rows: list[dict[str, float]], harder: dict[str, int] = HARDER) -> list[int]:
    """Difficulty rank of each row (1 = easiest): the mean over ``harder``'s metrics of the row's
    rank in that metric; ties by position."""
    n = len(rows)
    score = np.zeros(n)
    for key, sign in harder.items():
        v = sign * np.array([r[key] for r in rows], dtype=float)
        score += np.argsort(np.argsort(v, kind="stable"), kind="stable")
    order = np.argsort(score, kind="stable")
    out = np.empty(n, dtype=int)
    out[order] = np.arange(1, n + 1)
    return out.tolist()


def describe(m: dict[str, float]) -> str:
    """One line for a world file's ``description``."""
    return (
        f"Generated world: obstacles cover {m['density']:.1%} (dispersion {m['dispersion']:.3f}); "
        f"shortest lattice path {m['path_length']:.1f} long ({m['path_steps']} moves), "
        f"tortuosity {m['tortuosity']:.3f}, clearance min {m['path_min_clearance']:.2f} / mean {m['path_mean_clearance']:.2f}."
    )
