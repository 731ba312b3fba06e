"""Random team worlds: four families of starts and goals, clutter dropped as for one robot.

- ``swap``: two groups on opposite sides, each robot to a free slot on the other side;
- ``crossing``: one group straight across, the other perpendicular to it, through the middle;
- ``circle``: robots evenly on a circle, each to the antipodal point (``worlds/teams/team_circle.yaml``);
- ``corridor``: a walled corridor across the arena, the two groups going through it in
  opposite directions.

Starts and goals are integer points of a grid of spacing ``GAP`` (the circle's: rounded), the
layout is then flipped and (in a square arena) transposed at random, and clutter is dropped
with :mod:`~pathplan_cli.worldgen.generate`'s shapes and keep-out rule around every start and
goal. A draw in which some robot, alone, cannot reach its goal on the candidate lattice is
drawn again. World ``i`` of a batch has its own generator (``SeedSequence([seed, i])``).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from pathplan_cli import config, planar
from pathplan_cli.config.limits import MAX_ROBOTS
from pathplan_cli.errors import PathplanError
from pathplan_cli.worldgen.generate import TRIES, Params, _clutter, _yaml, nudge, rng_for
from pathplan_cli.worldgen.lattice import LatticePath, arrival_bound, shortest_path
from pathplan_cli.worldgen.metrics import HARDER, metrics, rank
from pathplan_cli.worldgen.suite import SUMMARY, check_batch, prepare, save_index

FAMILIES = ("swap", "crossing", "circle", "corridor")
TEAM = Params(width=80, height=80, density=(0.03, 0.15), v_max=3.0, goal_radius=2.0, keep_out=4.0, size=(2.0, 6.0))
"""The defaults of a team batch: the scale of ``worlds/teams/`` and ``experiments/team.yaml``."""
ROBOT_RADIUS = 1.0
GAP = 6  # [world units] spacing of the slots starts and goals are drawn from
NOTE = "# Solvable: each robot alone has a collision-free path on the candidate lattice (see the description)."
TEAM_SUMMARY = ("path_crossings", "makespan_bound", "arrival_sum_bound")
"""The team metrics of ``index.csv`` after the one-robot ones (those taken over the robots) and ``robots``."""
HARDER_TEAM = {**HARDER, "robots": +1, "path_crossings": +1}


@dataclass(frozen=True)
class Team:
    """The team part of a batch: ``robots`` LO..HI, one ``family`` or (None) the four in turn."""

    robots: tuple[int, int]
    family: str | None = None

    def pick(self, i: int) -> tuple[str, int]:
        """World ``i``'s family and number of robots: the families in turn, and for each
        family in turn the numbers LO..HI (one family: the numbers in turn)."""
        lo, hi = self.robots
        if self.family is not None:
            return self.family, lo + i % (hi - lo + 1)
        return FAMILIES[i % len(FAMILIES)], lo + (i // len(FAMILIES)) % (hi - lo + 1)

    def check(self, p: Params, n: int) -> None:
        """Every (family, robots) of the ``n`` worlds fits the arena, or an error naming the flag."""
        lo, hi = self.robots
        if not 2 <= lo <= hi <= MAX_ROBOTS:
            raise PathplanError(f"--robots must be R or LO,HI with 2 <= LO <= HI <= {MAX_ROBOTS}, got {lo},{hi}")
        if self.family is not None and self.family not in FAMILIES:
            raise PathplanError(f"--family must be one of {', '.join(FAMILIES)}, got {self.family!r}")
        for family, r in sorted({self.pick(i) for i in range(min(n, len(FAMILIES) * (hi - lo + 1)))}):
            room = capacity(family, p)
            if r > room:
                raise PathplanError(
                    f"--robots: the {family} family fits at most {room} robots in a {p.width} x {p.height} "
                    f"arena, not {r}; lower --robots, raise --size or choose another --family"
                )


@dataclass(frozen=True)
class TeamGenerated:
    """One team world: its file text, the validated model, each robot's shortest lattice path."""

    name: str
    text: str
    world: config.World
    family: str
    paths: list[LatticePath]
    metrics: dict[str, float]
    density_target: float


def _margin(p: Params) -> int:
    return int(np.ceil(p.keep_out)) + 2


def _grid(x0: float, x1: float, y0: float, y1: float) -> list[tuple[int, int]]:
    """Integer points ``GAP`` apart in ``[x0, x1] x [y0, y1]``, from the lower-left corner."""
    xs = range(int(np.ceil(x0)), int(np.floor(x1)) + 1, GAP)
    ys = range(int(np.ceil(y0)), int(np.floor(y1)) + 1, GAP)
    return [(x, y) for x in xs for y in ys]


def _sides(p: Params) -> tuple[list, list]:
    """Two columns of slots along the left wall and two along the right."""
    m, w, h = _margin(p), p.width, p.height
    return _grid(m, m + GAP, m, h - m), _grid(w - m - GAP, w - m, m, h - m)


def _lanes(p: Params) -> tuple[list, list]:
    """Two columns at the left wall and two rows at the bottom, away from the corners."""
    m, w, h = _margin(p), p.width, p.height
    return _grid(m, m + GAP, m + 2 * GAP, h - m - 2 * GAP), _grid(m + 2 * GAP, w - m - 2 * GAP, m, m + GAP)


def _corridor_x(p: Params) -> tuple[int, int]:
    return round(0.35 * p.width), round(0.65 * p.width)


def _rooms(p: Params) -> tuple[list, list]:
    """The slots left and right of the corridor's walls."""
    m, (x0, x1) = _margin(p), _corridor_x(p)
    return _grid(m, x0 - m, m, p.height - m), _grid(x1 + m, p.width - m, m, p.height - m)


def _circle_radius(p: Params) -> float:
    return min(p.width, p.height) / 2 - _margin(p)


def capacity(family: str, p: Params) -> int:
    """The most robots ``family`` places in the arena of ``p``."""
    if family == "circle":  # neighbours at least GAP apart
        rc = _circle_radius(p)
        fits = [r for r in range(2, MAX_ROBOTS + 1) if 2 * rc * np.sin(np.pi / r) >= GAP]
        return max(fits, default=0)
    if family == "crossing":  # each group in its own lanes
        a, b = _lanes(p)
        return min(2 * len(a), 2 * len(b) + 1)
    a, b = _sides(p) if family == "swap" else _rooms(p)
    return min(len(a), len(b))  # each side holds one group's starts and the other's goals


def _split(r: int) -> tuple[int, int]:
    return (r + 1) // 2, r // 2


def _exchange(rng: np.random.Generator, left: list, right: list, r: int) -> tuple[list, list]:
    """Group A starts on the left and B on the right; each robot's goal a free slot on the other side."""
    na, nb = _split(r)
    lp = [left[k] for k in rng.permutation(len(left))[:r]]
    rp = [right[k] for k in rng.permutation(len(right))[:r]]
    return lp[:na] + rp[:nb], rp[nb:] + lp[na:]


def _swap(rng, p: Params, r: int):
    return (*_exchange(rng, *_sides(p), r), [])


def _crossing(rng, p: Params, r: int):
    lanes_a, lanes_b = _lanes(p)
    na, nb = _split(r)
    a = [lanes_a[k] for k in rng.permutation(len(lanes_a))[:na]]
    b = [lanes_b[k] for k in rng.permutation(len(lanes_b))[:nb]]
    starts = a + b
    goals = [(p.width - x, y) for x, y in a] + [(x, p.height - y) for x, y in b]
    return starts, goals, []


def _circle(rng, p: Params, r: int):
    cx, cy, rc = p.width / 2, p.height / 2, _circle_radius(p)
    t = float(rng.uniform(0, 2 * np.pi)) + 2 * np.pi * np.arange(r) / r
    starts = [(int(np.rint(cx + rc * np.cos(a))), int(np.rint(cy + rc * np.sin(a)))) for a in t]
    return starts, [(2 * cx - x, 2 * cy - y) for x, y in starts], []


def _corridor(rng, p: Params, r: int):
    (x0, x1), width = _corridor_x(p), int(rng.integers(6, 11))
    y = int(rng.integers(round(0.35 * p.height), round(0.65 * p.height) + 1))
    lo, hi = y - width / 2, y + width / 2
    walls = [((x0, 0), (x1, lo)), ((x0, hi), (x1, p.height))]
    return (*_exchange(rng, *_rooms(p), r), walls)


LAYOUTS = {"swap": _swap, "crossing": _crossing, "circle": _circle, "corridor": _corridor}


def _orient(rng: np.random.Generator, p: Params, starts, goals, walls):
    """Flip the layout in x and in y at random, and transpose it when the arena is square."""
    fx, fy, tr = (bool(b) for b in rng.integers(0, 2, size=3))
    tr &= p.width == p.height

    def f(q):
        x, y = (p.width - q[0] if fx else q[0]), (p.height - q[1] if fy else q[1])
        return (y, x) if tr else (x, y)

    boxes = [(f(a), f(b)) for a, b in walls]
    rects = [
        {
            "type": "rectangle",
            "min": [_num(min(u, v)) for u, v in zip(a, b)],
            "max": [_num(max(u, v)) for u, v in zip(a, b)],
        }
        for a, b in boxes
    ]
    return [f(q) for q in starts], [f(q) for q in goals], rects


def _num(x: float):
    return int(x) if float(x).is_integer() else float(x)


def _robots(p: Params, family: str, starts, goals) -> list[dict]:
    """The robots' entries: ``a1, a2, ...`` and ``b1, ...`` for two groups, ``r1, ...`` on a circle."""
    na = len(starts) if family == "circle" else _split(len(starts))[0]
    names = [f"r{k + 1}" if family == "circle" else f"a{k + 1}" for k in range(na)]
    names += [f"b{k + 1}" for k in range(len(starts) - na)]
    return [
        {
            "name": name,
            "start": [_num(v) for v in s],
            "goal": [_num(v) for v in g],
            "initial_velocity": nudge(s, g),
            "goal_radius": p.goal_radius,
            "robot_radius": ROBOT_RADIUS,
        }
        for name, s, g in zip(names, starts, goals)
    ]


def solo(doc: dict, k: int, name: str, **change) -> config.World:
    """Robot ``k`` of the team document ``doc`` alone, as a one-robot world (its fields ``change``d)."""
    rest = {key: v for key, v in doc.items() if key != "robots"}
    robot = {key: v for key, v in doc["robots"][k].items() if key != "name"}
    return config.parse(config.World, rest | robot | change, f"{name}, robot {doc['robots'][k]['name']}")


def generate_team(seed: int, index: int, p: Params, family: str, r: int, name: str) -> TeamGenerated:
    """World ``index`` of the batch ``seed``: ``r`` robots of ``family``."""
    rng = rng_for(seed, index)
    for _ in range(TRIES):
        target = float(rng.uniform(*p.density))
        starts, goals, walls = _orient(rng, p, *LAYOUTS[family](rng, p, r))
        obstacles = walls + _clutter(rng, p, target, *starts, *goals)
        doc = {
            "name": name,
            "description": "",
            "arena": {"width": p.width, "height": p.height},
            "candidates": {"v_max": p.v_max, "step": 1},
            "max_steps": 100,
            "obstacles": obstacles,
            "robots": _robots(p, family, starts, goals),
        }
        config.parse(config.World, doc, name)  # every start and goal free, no two starts touching
        paths = [shortest_path(solo(doc, k, name)) for k in range(r)]
        if any(q is None for q in paths):
            continue
        doc["max_steps"] = int(np.ceil(3 * max(q.length for q in paths) / p.v_max))  # 3x the longest path
        world = config.parse(config.World, doc, name)
        alone = [solo(doc, k, name) for k in range(r)]
        m = team_metrics(world, alone, paths, solo(doc, 0, name, robot_radius=0))
        doc["description"] = describe(family, m)
        text = _yaml(doc, seed, index, target, NOTE)
        world = config.parse(config.World, yaml.safe_load(text), name)
        return TeamGenerated(name, text, world, family, paths, m, target)
    raise PathplanError(
        f"world {index} (seed {seed}, {family}, {r} robots): no draw in {TRIES} tries where every robot alone "
        f"reaches its goal at density {p.density[0]:g}-{p.density[1]:g}; lower --density"
    )


def crossings(paths: list[LatticePath]) -> int:
    """How many pairs of robots have shortest lattice paths that meet (cross or touch)."""
    count = 0
    for a, b in itertools.combinations(paths, 2):
        p, q = a.positions, b.positions
        if len(p) < 2 or len(q) < 2:
            continue
        hit = planar.segments_intersect(
            p[:-1, None, 0], p[:-1, None, 1], p[1:, None, 0], p[1:, None, 1], q[None, :-1, 0], q[None, :-1, 1],
            q[None, 1:, 0], q[None, 1:, 1],
        )  # fmt: skip
        count += bool(hit.any())
    return count


def team_metrics(
    world: config.World, alone: list[config.World], paths: list[LatticePath], bare: config.World
) -> dict[str, float]:
    """The one-robot metrics over the robots ``alone`` (mean, or the extreme where that is the point),
    the obstacles' (density, dispersion, free clearance) as a point robot sees them (``bare``), and the
    team's: its size, the crossing pairs of paths and the lattice lower bounds on arrival."""
    each = [metrics(w, q) for w, q in zip(alone, paths)]
    cover = metrics(bare, paths[0])
    bounds = [arrival_bound(world, k) for k in range(len(paths))]

    def mean(key):
        return float(np.mean([e[key] for e in each]))

    return {
        "robots": len(paths),
        "density": cover["density"],
        "dispersion": cover["dispersion"],
        "free_clearance_mean": cover["free_clearance_mean"],
        "path_length": mean("path_length"),
        "path_steps": max(e["path_steps"] for e in each),
        "straight_distance": mean("straight_distance"),
        "tortuosity": mean("tortuosity"),
        "path_min_clearance": min(e["path_min_clearance"] for e in each),
        "path_mean_clearance": mean("path_mean_clearance"),
        "path_crossings": crossings(paths),
        "makespan_bound": max(bounds),
        "arrival_sum_bound": sum(bounds),
    }


def describe(family: str, m: dict[str, float]) -> str:
    """One line for a team world file's ``description``."""
    pairs = m["robots"] * (m["robots"] - 1) // 2
    return (
        f"Generated team world ({family}, {m['robots']} robots): obstacles cover {m['density']:.1%}; "
        f"shortest lattice paths (each robot alone) {m['path_length']:.1f} long on average, "
        f"tortuosity {m['tortuosity']:.3f}, clearance min {m['path_min_clearance']:.2f}; "
        f"{m['path_crossings']} of {pairs} pairs of paths meet; makespan at least {m['makespan_bound']} steps."
    )


COLUMNS = [
    "file", "seed", "index", "family", "robots", "difficulty_rank", "density_target", "obstacles",
    *(k for k in SUMMARY if k not in ("obstacles", "max_steps")),
    *TEAM_SUMMARY, "max_steps",
]  # fmt: skip


def write(
    out: Path,
    n: int,
    seed: int,
    p: Params,
    team: Team,
    force: bool = False,
    progress: Callable[[int], None] | None = None,
) -> list[dict]:
    """Generate ``n`` team worlds into ``out`` and index them; the rows of ``index.csv``."""
    check_batch(n, seed)
    p.check()
    team.check(p, n)
    prepare(out, force)
    rows = []
    for i in range(n):
        family, r = team.pick(i)
        g = generate_team(seed, i, p, family, r, f"{out.name}-{i:03d}")
        (out / f"{g.name}.yaml").write_text(g.text, encoding="utf-8")
        rows.append(
            {
                "file": f"{g.name}.yaml",
                "seed": seed,
                "index": i,
                "family": family,
                "difficulty_rank": 0,
                "density_target": g.density_target,
                "obstacles": len(g.world.obstacles),
                **g.metrics,
                "max_steps": g.world.max_steps,
            }
        )
        if progress:
            progress(i + 1)
    save_index(out, rows, COLUMNS, rank(rows, HARDER_TEAM))
    return rows
