"""The start/goal check of config and the core's ``Dist`` (Eq. 5) are one computation.

``config.clearance`` works a point at a time on the planar predicates, with no
import of the core; ``Geometry.dist`` broadcasts the same predicates over
arrays. On random points of random worlds (boundaries, vertices and lattice
points included) they agree to the last bit.
"""

from __future__ import annotations

import ast
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pathplan_cli import config
from pathplan_cli.config import World
from pathplan_cli.config.load import _bundled_dirs
from pathplan_cli.core.geometry import Geometry

PACKAGE = Path(config.__file__).resolve().parents[1]


def random_world(rng: np.random.Generator) -> World:
    """Obstacles in ``[20, 80]^2`` of a 100 x 100 arena, start and goal in the free corners."""
    obstacles: list[dict] = []
    for _ in range(rng.integers(1, 6)):
        kind = rng.choice(["rectangle", "circle", "polygon"])
        c = rng.uniform(30, 70, size=2)
        if rng.random() < 0.5:
            c = np.round(c)
        if kind == "rectangle":
            half = rng.uniform(1, 10, size=2)
            obstacles.append({"type": kind, "min": (c - half).tolist(), "max": (c + half).tolist()})
        elif kind == "circle":
            obstacles.append({"type": kind, "center": c.tolist(), "radius": float(rng.uniform(0.5, 10))})
        else:  # star-shaped around c (angular gaps < pi): a simple polygon
            m = int(rng.integers(3, 9))
            ang = (np.arange(m) + rng.uniform(0, 0.4, size=m)) * (2 * math.pi / m)
            rad = rng.uniform(1, 10, size=m)
            v = np.stack([c[0] + rad * np.cos(ang), c[1] + rad * np.sin(ang)], axis=1)
            obstacles.append({"type": kind, "vertices": v.tolist()})
    doc = {
        "arena": {"width": 100, "height": 100},
        "start": [5, 5],
        "goal": [95, 95],
        "obstacles": obstacles,
        "robot_radius": float(rng.choice([0.0, rng.uniform(0, 2)])),
    }
    return config.parse(World, doc, "random world")


def probe_points(world: World, rng: np.random.Generator) -> np.ndarray:
    """Uniform points in and around the arena, lattice points, and every obstacle vertex and edge midpoint."""
    pts = [rng.uniform(-5, 105, size=(300, 2)), np.round(rng.uniform(-2, 102, size=(200, 2)))]
    outlines, circles = config.obstacle_outlines(world)
    for o in outlines:
        v = np.array(o, dtype=float)
        pts += [v, (v + np.roll(v, -1, axis=0)) / 2]
    for cx, cy, r in circles:
        pts.append(np.array([[cx + r, cy], [cx, cy - r], [cx, cy]]))
    pts.append(np.array([[0, 50], [100, 100], [50, 0]], dtype=float))
    return np.concatenate(pts)


@pytest.mark.parametrize("seed", range(25))
def test_config_clearance_equals_geometry_dist(seed):
    rng = np.random.default_rng(seed)
    world = random_world(rng)
    p = probe_points(world, rng)
    core = Geometry.from_world(world).dist(p)
    mine = np.array([config.clearance(world, x, y) for x, y in p])
    assert np.array_equal(core.view(np.int64), mine.view(np.int64))
    assert (core == 0).any() and (core > 0).any()


def test_config_imports_nothing_from_the_core():
    code = "import sys, pathplan_cli.config; print(sorted(m for m in sys.modules if m.startswith('pathplan')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert "pathplan_cli.core" not in out, out
    tree = ast.parse((PACKAGE / "config" / "models.py").read_text())
    imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    imported |= {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    # from pathplan_cli import planar, and the limits' constants (tests/test_limits.py: they import only errors)
    assert {m for m in imported if m and m.startswith("pathplan")} == {"pathplan_cli", "pathplan_cli.config"}
    names = {(n.module, a.name) for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) for a in n.names}
    assert {x for x in names if x[0].startswith("pathplan")} == {
        ("pathplan_cli", "planar"),
        ("pathplan_cli.config", "limits"),
    }


def test_bundled_files_are_found_beside_the_package():
    assert _bundled_dirs("worlds") == [PACKAGE / "data" / "worlds", PACKAGE.parent / "worlds"]
    assert set(config.bundled("worlds")) >= {"fig1", "narrow_passage", "u_trap"}
