"""Random worlds in the style of the BARN benchmark: a walled room, clutter, start and goal far apart.

BARN grows obstacles on an occupancy grid by cellular automata; here the clutter is
rectangles, discs and star-shaped polygons dropped uniformly at random until they
cover a target fraction of the arena. Start and goal sit in opposite corner regions,
at least ``0.6`` of the diagonal apart, with a free disc around each. One
``numpy.random.Generator`` per world, seeded by ``SeedSequence([seed, index])``, so
world ``i`` does not depend on how many others are drawn. A draw whose goal cannot be
reached on the candidate lattice is thrown away and drawn again.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import yaml

from pathplan_cli import config
from pathplan_cli.core.geometry import polygon_distance
from pathplan_cli.errors import PathplanError
from pathplan_cli.worldgen.lattice import LatticePath, shortest_path

MAX_DENSITY = 0.5
MIN_SEPARATION = 0.6  # start-goal distance as a fraction of the diagonal
TRIES = 25  # draws per world before giving up
MAX_SHAPES = 400


@dataclass(frozen=True)
class Params:
    """What ``pathplan worlds generate`` varies; every world of a batch shares them."""

    width: int = 150
    height: int = 150
    density: tuple[float, float] = (0.05, 0.35)
    """Covered fraction of the arena: each world's target is drawn uniformly from this range."""
    v_max: float = 10.0
    goal_radius: float = 4.0
    keep_out: float = 8.0
    """Free radius around start and goal [world units]."""
    size: tuple[float, float] = (5.0, 20.0)
    """Range of an obstacle's radius [world units]."""

    def check(self) -> None:
        lo, hi = self.density
        if not 0 <= lo <= hi <= MAX_DENSITY:
            raise PathplanError(
                f"--density must lie in [0, {MAX_DENSITY}] (or be a range LO,HI in it), got {lo:g},{hi:g}"
            )
        if not (40 <= self.width <= 1000 and 40 <= self.height <= 1000):
            raise PathplanError(f"--size must be W,H with each in [40, 1000], got {self.width},{self.height}")
        if not 1 <= self.v_max <= 30:
            raise PathplanError(f"--v-max must lie in [1, 30], got {self.v_max:g}")


@dataclass(frozen=True)
class Generated:
    """One world: its file text, the validated model and its shortest lattice path."""

    name: str
    text: str
    world: config.World
    path: LatticePath
    density_target: float


def rng_for(seed: int, index: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([seed, index]))


def generate(seed: int, index: int, params: Params, name: str, describe=None) -> Generated:
    """World ``index`` of the batch ``seed``; ``describe(world, path)`` gives its description."""
    rng = rng_for(seed, index)
    for _ in range(TRIES):
        target = float(rng.uniform(*params.density))
        start, goal = _endpoints(rng, params)
        obstacles = _clutter(rng, params, target, start, goal)
        doc = _document(name, params, start, goal, obstacles)
        world = config.parse(config.World, doc, name)
        path = shortest_path(world)
        if path is None:
            continue
        doc["max_steps"] = int(np.ceil(3 * path.length / params.v_max))  # 3x the path at full speed
        doc["description"] = describe(world, path) if describe else ""
        text = _yaml(doc, seed, index, target)
        world = config.parse(config.World, yaml.safe_load(text), name)
        return Generated(name, text, world, path, target)
    raise PathplanError(
        f"world {index} (seed {seed}): no solvable draw in {TRIES} tries at density "
        f"{params.density[0]:g}-{params.density[1]:g}; lower --density"
    )


def _endpoints(rng: np.random.Generator, p: Params) -> tuple[list[int], list[int]]:
    """Start in a random corner region, goal in the opposite one, far apart."""
    m = int(np.ceil(p.keep_out)) + 2
    diag = float(np.hypot(p.width, p.height))
    while True:
        flip_x, flip_y = rng.integers(0, 2, size=2)
        a = [int(rng.integers(m, int(0.3 * p.width) + 1)), int(rng.integers(m, int(0.3 * p.height) + 1))]
        b = [int(rng.integers(m, int(0.3 * p.width) + 1)), int(rng.integers(m, int(0.3 * p.height) + 1))]
        b = [p.width - b[0], p.height - b[1]]
        if flip_x:
            a[0], b[0] = p.width - a[0], p.width - b[0]
        if flip_y:
            a[1], b[1] = p.height - a[1], p.height - b[1]
        if np.hypot(b[0] - a[0], b[1] - a[1]) >= MIN_SEPARATION * diag:
            return a, b


def _cells(p: Params) -> np.ndarray:
    """Centres of the unit cells of the arena, ``(W * H, 2)``."""
    x, y = np.meshgrid(np.arange(p.width) + 0.5, np.arange(p.height) + 0.5, indexing="ij")
    return np.stack([x.ravel(), y.ravel()], axis=1)


def _clutter(rng: np.random.Generator, p: Params, target: float, *points) -> list[dict]:
    """Shapes dropped at random, skipping any that would crowd one of ``points`` (start and goal, or a
    team's starts and goals), until ``target`` is covered."""
    cells = _cells(p)
    ends = np.array(points, dtype=float)
    covered = np.zeros(len(cells), dtype=bool)
    shapes: list[dict] = []
    for _ in range(MAX_SHAPES):
        if covered.mean() >= target:
            break
        shape = _shape(rng, p)
        outline, disc = _outline(shape)
        if disc is not None:
            cx, cy, r = disc
            near = np.hypot(ends[:, 0] - cx, ends[:, 1] - cy) - r
            inside = np.hypot(cells[:, 0] - cx, cells[:, 1] - cy) <= r
        else:
            near = polygon_distance(ends, outline)
            inside = polygon_distance(cells, outline) <= 0
        if near.min() <= p.keep_out:
            continue
        covered |= inside
        shapes.append(shape)
    return shapes


def _shape(rng: np.random.Generator, p: Params) -> dict:
    kind = int(rng.integers(0, 3))
    cx, cy = float(rng.uniform(0, p.width)), float(rng.uniform(0, p.height))
    r = float(rng.uniform(*p.size))
    if kind == 0:
        return {"type": "circle", "center": [_r(cx), _r(cy)], "radius": _r(r)}
    if kind == 1:
        hx, hy = r * rng.uniform(0.3, 1.0, size=2)
        x0, x1 = max(0.0, cx - hx), min(float(p.width), cx + hx)
        y0, y1 = max(0.0, cy - hy), min(float(p.height), cy + hy)
        return {"type": "rectangle", "min": [_r(x0), _r(y0)], "max": [_r(x1), _r(y1)]}
    k = int(rng.integers(3, 8))
    # star-shaped around the centre (angles increasing, at least pi/k apart): always simple
    gaps = rng.uniform(1.0, 2.0, size=k)
    angles = float(rng.uniform(0, 2 * np.pi)) + np.cumsum(gaps) / gaps.sum() * 2 * np.pi
    radii = r * rng.uniform(0.5, 1.0, size=k)
    return {
        "type": "polygon",
        "vertices": [[_r(cx + q * np.cos(t)), _r(cy + q * np.sin(t))] for q, t in zip(radii, angles)],
    }


def _outline(shape: dict) -> tuple[np.ndarray | None, tuple[float, float, float] | None]:
    if shape["type"] == "circle":
        return None, (*shape["center"], shape["radius"])
    if shape["type"] == "rectangle":
        (x0, y0), (x1, y1) = shape["min"], shape["max"]
        return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=float), None
    return np.array(shape["vertices"], dtype=float), None


def _r(x: float) -> float:
    return round(float(x), 1)


def nudge(start, goal) -> list[int]:
    """An initial velocity of about 2 toward the goal, rounded (no tie from rest, ``docs/model.md``)."""
    d = np.array(goal, dtype=float) - np.array(start, dtype=float)
    return np.rint(2 * d / np.hypot(*d)).astype(int).tolist()


def _document(name: str, p: Params, start, goal, obstacles: list[dict]) -> dict:
    v0 = nudge(start, goal)
    return {
        "name": name,
        "description": "",
        "arena": {"width": p.width, "height": p.height},
        "start": start,
        "goal": goal,
        "initial_velocity": v0,
        "goal_radius": p.goal_radius,
        "robot_radius": 0,
        "candidates": {"v_max": p.v_max, "step": 1},
        "max_steps": 100,
        "obstacles": obstacles,
    }


def _flow(x) -> str:
    return yaml.safe_dump(x, default_flow_style=True, width=10_000, sort_keys=False).strip()


SOLVABLE = "# Solvable: the shortest collision-free path on the candidate lattice is in the description."


def _yaml(doc: dict, seed: int, index: int, target: float, note: str = SOLVABLE) -> str:
    """The world file: a header, scalar keys in block style, one obstacle (or robot) per line."""
    lines = [
        f"# Generated by `pathplan worlds generate` (seed {seed}, world {index}, density target {target:.3f}).",
        note,
    ]
    for key, value in doc.items():
        if key in ("obstacles", "robots"):
            lines.append(f"{key}:" if value else f"{key}: []")
            lines += [f"  - {_flow(item)}" for item in value]
        elif isinstance(value, dict | list):
            lines.append(f"{key}: {_flow(value)}")
        else:
            lines.append(yaml.safe_dump({key: value}, width=10_000).strip())
    return "\n".join(lines) + "\n"
