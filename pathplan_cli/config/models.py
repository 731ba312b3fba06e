"""The configuration as frozen, validated pydantic models: ``World`` (here) and ``Experiment``
(:mod:`pathplan_cli.config.experiment`, built on this module's field types).

Every field is checked once, here; the core trusts what it is given. The
defaults of the fields marked *(choice)* are the readings of the paper fixed in
``docs/model.md``. Lengths are in world units, velocities in world units per
step. The project imports are :mod:`pathplan_cli.planar` (the start/goal
clearance check uses the same predicates and arithmetic as the core's
``Geometry.dist``, Eq. 5, so a world that loads is one the core accepts) and
the bounds of :mod:`pathplan_cli.config.limits` (constants only).
"""

from __future__ import annotations

from typing import Annotated, Literal, Union

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_serializer, model_validator

from pathplan_cli import planar
from pathplan_cli.config import limits as lim

Point = tuple[float, float]
# strict: YAML's `true` is not a number, "3" is not a number; an int is a fine float.
# Every bound is a constant of config/limits.py (docs/limits.md says why).
_num = {"allow_inf_nan": False, "strict": True}
NonNeg = Annotated[float, Field(ge=0, le=lim.MAX_WEIGHT, **_num)]
Length = Annotated[float, Field(gt=0, le=lim.MAX_LENGTH, **_num)]
NonNegLength = Annotated[float, Field(ge=0, le=lim.MAX_LENGTH, **_num)]
Coord = Annotated[float, Field(ge=-lim.MAX_LENGTH, le=lim.MAX_LENGTH, **_num)]
Constant = Annotated[float, Field(ge=-lim.MAX_CONSTANT, le=lim.MAX_CONSTANT, **_num)]
Weight = Annotated[float, Field(ge=-lim.MAX_WEIGHT, le=lim.MAX_WEIGHT, **_num)]
Count = Annotated[int, Field(gt=0, le=lim.MAX_EPISODES, strict=True)]
Name = Annotated[str, Field(max_length=lim.MAX_NAME_CHARS)]
Text = Annotated[str, Field(max_length=lim.MAX_DESCRIPTION_CHARS)]
XY = tuple[Coord, Coord]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=False)


# --------------------------------------------------------------------------- world
class Rectangle(_Strict):
    """Axis-aligned rectangle ``[min.x, max.x] x [min.y, max.y]``."""

    type: Literal["rectangle"]
    min: XY
    """Lower-left corner [world units]."""
    max: XY
    """Upper-right corner [world units]."""

    @model_validator(mode="after")
    def _ordered(self) -> Rectangle:
        if not (self.min[0] < self.max[0] and self.min[1] < self.max[1]):
            raise ValueError("`min` must be below and left of `max` (a rectangle of positive area)")
        return self

    def vertices(self) -> list[Point]:
        (x0, y0), (x1, y1) = self.min, self.max
        return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


class Circle(_Strict):
    """Closed disc of ``radius`` around ``center``."""

    type: Literal["circle"]
    center: XY
    """Centre [world units]."""
    radius: Length
    """Radius [world units]."""


class Polygon(_Strict):
    """Simple polygon (no edge meets another except its neighbours at their shared vertex)."""

    type: Literal["polygon"]
    vertices: list[XY] = Field(min_length=3, max_length=lim.MAX_POLYGON_VERTICES)
    """Corners in order, either winding; the last joins the first [world units]."""

    @model_validator(mode="after")
    def _simple(self) -> Polygon:
        v = self.vertices
        n = len(v)
        if len(set(v)) < n:
            raise ValueError("polygon is not simple: a vertex is repeated")
        if all(_orient(v[0], v[1], p) == 0 for p in v[2:]):
            raise ValueError("polygon has zero area: its vertices lie on one line")
        # Edge i runs v[i] -> v[i+1]. The first offending pair (i, j), i < j, in row order:
        # adjacent edges may share only their vertex, others nothing.
        problems = []
        for i, j in [(i, i + 1) for i in range(n - 1)] + [(0, n - 1)]:
            a, b, c, d = v[i], v[(i + 1) % n], v[j], v[(j + 1) % n]
            shared, other_i, other_j = (b, a, d) if j == i + 1 else (a, b, c)
            if _orient(other_i, shared, other_j) == 0 and _dot(other_i, shared, other_j) > 0:
                problems.append((i, j, f"polygon is not simple: edges {i} and {j} fold back onto each other"))
        crossing = _first_crossing(v)
        if crossing is not None:
            i, j = crossing
            problems.append((i, j, f"polygon is not simple: edge {i} meets edge {j}"))
        if problems:
            raise ValueError(min(problems)[2])
        area = 0.5 * sum(v[i][0] * v[(i + 1) % n][1] - v[(i + 1) % n][0] * v[i][1] for i in range(n))
        if abs(area) < 1e-12:
            raise ValueError("polygon has zero area")
        return self


def _first_crossing(v: list[Point]) -> tuple[int, int] | None:
    """The first pair ``(i, j)``, ``i < j``, of non-adjacent edges that meet, all pairs at once."""
    p = np.array(v, dtype=float)
    q = np.roll(p, -1, axis=0)
    n = len(p)
    hit = planar.segments_intersect(
        p[:, None, 0],
        p[:, None, 1],
        q[:, None, 0],
        q[:, None, 1],
        p[None, :, 0],
        p[None, :, 1],
        q[None, :, 0],
        q[None, :, 1],
    )
    hit = np.triu(hit, k=2)  # j >= i + 2: not the same edge, not neighbours
    hit[0, n - 1] = False  # the last edge neighbours the first
    found = np.argwhere(hit)
    return (int(found[0][0]), int(found[0][1])) if len(found) else None


def _orient(a: Point, b: Point, c: Point) -> float:
    return planar.cross(a[0], a[1], b[0], b[1], c[0], c[1])


def _dot(a: Point, o: Point, b: Point) -> float:
    """``(a - o) . (b - o)``: positive when a and b lie on the same side of o."""
    return (a[0] - o[0]) * (b[0] - o[0]) + (a[1] - o[1]) * (b[1] - o[1])


Obstacle = Annotated[Union[Rectangle, Circle, Polygon], Field(discriminator="type")]


class Arena(_Strict):
    """The walled rectangle ``[0, width] x [0, height]``."""

    width: Length
    """[world units]"""
    height: Length
    """[world units]"""


class CandidateSet(_Strict):
    """Velocity lattice ``{(i*step, j*step) : |(i, j)*step| <= v_max}`` *(choice)*."""

    v_max: Length = 15.0
    """Largest speed [world units / step]."""
    step: Length = 1.0
    """Lattice spacing ``s`` [world units / step]."""

    @model_validator(mode="after")
    def _bounded(self) -> CandidateSet:
        problem = lim.candidates_problem(self.v_max, self.step)
        if problem:
            raise ValueError(problem)
        return self


ROBOT_KEYS = ("start", "goal", "initial_velocity", "goal_radius", "robot_radius")
"""A robot's own fields: top-level in a one-robot world, one entry of ``robots`` in a team's."""


class Robot(_Strict):
    """One robot of a team (``World.robots``); the defaults are those of a one-robot world."""

    name: Name
    """Unique within the team; names the robot in outputs and logs."""
    start: XY
    """``r_0`` [world units]."""
    goal: XY
    """``r_goal`` [world units]."""
    initial_velocity: XY = (0.0, 0.0)
    """``v_{-1}`` of Eq. (4) [world units / step]."""
    goal_radius: NonNegLength = 1.0
    """Arrival when ``|r_goal - r_t| <= goal_radius`` [world units]."""
    robot_radius: NonNegLength = 0.0
    """The robot's disc [world units]; two robots collide when their discs touch."""


class World(_Strict):
    """A robot's world: walls, obstacles, start, goal and the robot's action set.

    Start and goal must lie in the arena with clearance ``Dist > 0`` (Eq. 5).
    """

    name: Name = "world"
    """Short name, used in titles and run directories."""
    description: Text = ""
    """Free text."""
    arena: Arena
    """The walls."""
    obstacles: Annotated[list[Obstacle], Field(max_length=lim.MAX_OBSTACLES)] = []
    """Closed obstacles: a point on a boundary has ``Dist = 0``."""
    start: XY
    """``r_0`` [world units]."""
    goal: XY
    """``r_goal`` [world units]."""
    initial_velocity: XY = (0.0, 0.0)
    """``v_{-1}`` of Eq. (4) [world units / step]."""
    goal_radius: NonNegLength = 1.0
    """Arrival when ``|r_goal - r_t| <= goal_radius`` [world units] *(choice)*."""
    robot_radius: NonNegLength = 0.0
    """0: a point robot, as in the paper. Clearances are measured from the disc's edge [world units]."""
    candidates: CandidateSet = CandidateSet()
    """The velocity set ``V`` searched at every step."""
    max_steps: Annotated[int, Field(gt=0, le=lim.MAX_STEPS, strict=True)] = 100
    """Episode length limit [steps]; a timeout scores ``R_time = 0`` *(choice)*."""
    robots: Annotated[list[Robot], Field(min_length=1, max_length=lim.MAX_ROBOTS)] | None = None
    """A team (the paper's Sect. 5), instead of the top-level ``start``, ``goal``, ...: the
    top-level fields then hold robot 0's values and are not written back out."""

    @model_validator(mode="before")
    @classmethod
    def _robot_zero_on_top(cls, data):
        # With `robots`, the top-level robot fields are robot 0's (code reading world.start
        # reads robot 0); given beside `robots` they would be ambiguous.
        if not isinstance(data, dict) or data.get("robots") is None:
            return data
        both = [k for k in ROBOT_KEYS if k in data]
        if both:
            raise ValueError(f"`{both[0]}`: give either `robots` or a top-level `{both[0]}`, not both")
        first = data["robots"][0] if isinstance(data["robots"], list) and data["robots"] else None
        if isinstance(first, dict):
            # a robot 0 missing its start is reported once, at robots[0].start
            data = {**data, "start": (0, 0), "goal": (0, 0)} | {k: first[k] for k in ROBOT_KEYS if k in first}
        return data

    @model_serializer(mode="wrap")
    def _team_without_top(self, handler):
        data = handler(self)
        if data.get("robots") is None:
            data.pop("robots", None)  # a one-robot world's files stay as they were
        else:
            for k in ROBOT_KEYS:
                data.pop(k, None)
        return data

    @property
    def team(self) -> list[Robot]:
        """The robots: ``robots``, or the one robot of a classic world (named ``robot``)."""
        if self.robots is not None:
            return list(self.robots)
        return [Robot(name="robot", **{k: getattr(self, k) for k in ROBOT_KEYS})]

    @model_validator(mode="after")
    def _start_and_goal_are_free(self) -> World:
        # The vertex total first: the clearance check below walks every edge.
        total = sum(len(ob.vertices()) if isinstance(ob, Rectangle) else 0 for ob in self.obstacles)
        total += sum(len(ob.vertices) for ob in self.obstacles if isinstance(ob, Polygon))
        if total > lim.MAX_TOTAL_VERTICES:
            raise ValueError(
                f"`obstacles`: {total:,} polygon vertices in all (a rectangle has 4), "
                f"more than the limit of {lim.MAX_TOTAL_VERTICES:,}"
            )
        for name in ("start", "goal") if self.robots is None else ():  # a team's: in _team_is_free
            x, y = getattr(self, name)
            if not (0 <= x <= self.arena.width and 0 <= y <= self.arena.height):
                raise ValueError(f"`{name}` {list(getattr(self, name))} lies outside the arena")
            if clearance(self, x, y) <= 0:
                raise ValueError(
                    f"`{name}` {list(getattr(self, name))} is inside an obstacle or on a wall "
                    f"(clearance 0 with robot_radius {self.robot_radius})"
                )
        return self

    @model_validator(mode="after")
    def _team_is_free(self) -> World:
        if self.robots is None:
            return self
        names = [r.name for r in self.robots]
        for i, n in enumerate(names):
            if n in names[:i]:
                raise ValueError(f"`robots[{i}].name`: {n!r} is already the name of robots[{names.index(n)}]")
        for i, r in enumerate(self.robots):
            for key in ("start", "goal"):
                x, y = getattr(r, key)
                if not (0 <= x <= self.arena.width and 0 <= y <= self.arena.height):
                    raise ValueError(f"`robots[{i}].{key}` {list(getattr(r, key))} lies outside the arena")
                if clearance(self, x, y, r.robot_radius) <= 0:
                    raise ValueError(
                        f"`robots[{i}].{key}` {list(getattr(r, key))} is inside an obstacle or on a wall "
                        f"(clearance 0 with robot_radius {r.robot_radius})"
                    )
        # What cannot be planned: two robots touching at t = 0, or two goals no robot pair can both
        # reach without touching (the farthest points of the goal discs, ||g_i - g_j|| + r_i + r_j, within
        # rho_i + rho_j). A goal on another robot's start is allowed: that robot may have left.
        for i, a in enumerate(self.robots):
            for j in range(i + 1, len(self.robots)):
                b = self.robots[j]
                touch = a.robot_radius + b.robot_radius
                d = float(np.hypot(a.start[0] - b.start[0], a.start[1] - b.start[1]))
                if d <= touch:
                    raise ValueError(
                        f"`robots[{j}].start` {list(b.start)} overlaps robots[{i}]'s start {list(a.start)} "
                        f"(centres {d:g} apart, radii {b.robot_radius:g} + {a.robot_radius:g})"
                    )
                d = float(np.hypot(a.goal[0] - b.goal[0], a.goal[1] - b.goal[1]))
                if d + a.goal_radius + b.goal_radius <= touch:
                    raise ValueError(
                        f"`robots[{j}].goal` {list(b.goal)} overlaps robots[{i}]'s goal {list(a.goal)}: the two "
                        f"cannot both arrive without touching (centres {d:g} apart, goal_radius {b.goal_radius:g} + "
                        f"{a.goal_radius:g}, radii {b.robot_radius:g} + {a.robot_radius:g})"
                    )
        return self


def obstacle_outlines(world: World) -> tuple[list[list[Point]], list[tuple[float, float, float]]]:
    """The world's obstacles as geometry: the outline of every polygonal one (rectangles and
    polygons, in file order) and ``(cx, cy, r)`` of every disc. The one place that tells
    obstacle types apart; geometry, scenes and plots draw from it."""
    outlines: list[list[Point]] = []
    circles: list[tuple[float, float, float]] = []
    for ob in world.obstacles:
        if isinstance(ob, Circle):
            circles.append((ob.center[0], ob.center[1], ob.radius))
        elif isinstance(ob, Rectangle):
            outlines.append(ob.vertices())
        else:
            outlines.append(list(ob.vertices))
    return outlines, circles


def clearance(world: World, x: float, y: float, radius: float | None = None) -> float:
    """``Dist_rho`` (Eq. 5) of the point ``(x, y)``: 0 inside an obstacle, on it or outside the walls.
    ``radius``: the robot's ``rho`` (default the world's ``robot_radius``).

    One point at a time, the same operations as ``pathplan_cli.core.geometry.Geometry.dist``
    (a property test holds the two equal); for validation only, never on the hot path.
    """
    x, y = float(x), float(y)
    w, h = float(world.arena.width), float(world.arena.height)
    d = np.maximum(np.minimum(np.minimum(x, w - x), np.minimum(y, h - y)), 0.0)
    outlines, circles = obstacle_outlines(world)
    for outline in outlines:
        xs = [float(vx) for vx, _ in outline]
        ys = [float(vy) for _, vy in outline]
        if planar.point_in_polygon(x, y, xs, ys):
            return 0.0
        m = len(xs)
        for i in range(m):
            j = (i + 1) % m
            d = np.minimum(d, planar.point_segment_distance(x, y, xs[i], ys[i], xs[j], ys[j]))
    for cx, cy, r in circles:
        d = np.minimum(d, np.maximum(np.hypot(x - float(cx), y - float(cy)) - float(r), 0.0))
    rho = world.robot_radius if radius is None else radius
    return float(np.maximum(d - float(rho), 0.0))
