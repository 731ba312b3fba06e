"""Foxglove ``SceneUpdate`` messages of the ``/world`` and ``/path`` topics (docs/log-schema.md).

Obstacle shapes come from :func:`pathplan_cli.config.obstacle_outlines`: every
polygonal obstacle (rectangles included) is a filled triangle list with its
outline, every disc a cylinder. Polygons are triangulated by ``mapbox_earcut``.
"""

from __future__ import annotations

from typing import Any

import mapbox_earcut
import numpy as np
from foxglove_schemas_protobuf.Color_pb2 import Color
from foxglove_schemas_protobuf.KeyValuePair_pb2 import KeyValuePair
from foxglove_schemas_protobuf.LinePrimitive_pb2 import LinePrimitive
from foxglove_schemas_protobuf.Point3_pb2 import Point3
from foxglove_schemas_protobuf.Pose_pb2 import Pose
from foxglove_schemas_protobuf.SceneEntity_pb2 import SceneEntity
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from foxglove_schemas_protobuf.Vector3_pb2 import Vector3

from pathplan_cli.config import World, obstacle_outlines

FRAME = "world"
"""``frame_id`` of every SceneUpdate entity."""
OBSTACLE_COLOR = (0.45, 0.45, 0.5, 1.0)


def _color(r: float, g: float, b: float, a: float = 1.0) -> Color:
    return Color(r=r, g=g, b=b, a=a)


def _pose(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> Pose:
    pose = Pose()
    pose.position.x, pose.position.y, pose.position.z = x, y, z
    pose.orientation.w = 1.0
    return pose


def _pt(x: float, y: float, z: float = 0.0) -> Point3:
    return Point3(x=float(x), y=float(y), z=z)


def triangulate(vertices) -> list[tuple[int, int, int]]:
    """Triangles of a simple polygon (either orientation) as vertex index triples."""
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 2)
    idx = mapbox_earcut.triangulate_float64(v, np.array([len(v)], dtype=np.uint32))
    return [tuple(t) for t in np.asarray(idx, dtype=np.int64).reshape(-1, 3).tolist()]


def world_scene(world: World, timestamp_ns: int = 0) -> SceneUpdate:
    """``/world``: walls (a line loop), obstacles (triangle lists with outlines, cylinders), start and goal."""
    up = SceneUpdate()

    def entity(eid: str, kind: str | None = None) -> SceneEntity:
        e = up.entities.add(id=eid, frame_id=FRAME)
        e.timestamp.FromNanoseconds(timestamp_ns)
        if kind:
            e.metadata.append(KeyValuePair(key="type", value=kind))
        return e

    W, H = float(world.arena.width), float(world.arena.height)
    walls = entity("walls")
    walls.lines.add(
        type=LinePrimitive.LINE_LOOP,
        pose=_pose(),
        thickness=3,
        scale_invariant=True,
        points=[_pt(0, 0), _pt(W, 0), _pt(W, H), _pt(0, H)],
        color=_color(0.1, 0.1, 0.1),
    )
    outlines, discs = obstacle_outlines(world)
    for j, outline in enumerate(outlines):
        e = entity(f"obstacle/{j}", "polygon")
        tri = e.triangles.add(pose=_pose(0, 0, 0.01), color=_color(*OBSTACLE_COLOR))
        for t in triangulate(outline):
            tri.points.extend(_pt(*outline[k]) for k in t)
        e.lines.add(
            type=LinePrimitive.LINE_LOOP,
            pose=_pose(),
            thickness=2,
            scale_invariant=True,
            points=[_pt(*p, 0.02) for p in outline],
            color=_color(0.2, 0.2, 0.25),
        )
    for j, (cx, cy, r) in enumerate(discs, start=len(outlines)):
        d = 2 * float(r)
        entity(f"obstacle/{j}", "circle").cylinders.add(
            pose=_pose(cx, cy, 1.0),
            size=Vector3(x=d, y=d, z=2.0),
            bottom_scale=1,
            top_scale=1,
            color=_color(*OBSTACLE_COLOR),
        )
    for name, p, col in (("start", world.start, (0.1, 0.7, 0.2)), ("goal", world.goal, (0.85, 0.15, 0.1))):
        e = entity(name)
        e.spheres.add(pose=_pose(*p, 0.5), size=Vector3(x=3, y=3, z=3), color=_color(*col))
        e.texts.add(
            pose=_pose(p[0], p[1], 4.0),
            billboard=True,
            font_size=14,
            scale_invariant=True,
            color=_color(*col),
            text=name,
        )
        if name == "goal" and world.goal_radius > 0:
            d = 2 * float(world.goal_radius)
            e.cylinders.add(
                pose=_pose(*p, 0.05),
                size=Vector3(x=d, y=d, z=0.1),
                bottom_scale=1,
                top_scale=1,
                color=_color(*col, 0.3),
            )
    return up


TEAM_COLOURS = ((0.12, 0.47, 0.71), (1.0, 0.5, 0.05), (0.17, 0.63, 0.17), (0.84, 0.15, 0.16),
                (0.58, 0.4, 0.74), (0.55, 0.34, 0.29), (0.89, 0.47, 0.76), (0.5, 0.5, 0.5))  # fmt: skip
"""Robot ``i``'s colour in ``/path`` (matplotlib's tab10, as in the figures)."""


def path_scene(batch, i: int, timestamp_ns: int, info: dict[str, Any]) -> SceneUpdate:
    """``/path`` of episode row ``i`` of ``batch`` (an ``EpisodeBatch``): one entity ``path``
    (replaced each time) with every robot's line ``r_0 .. r_N`` (a robot alone in blue, a team's
    robots in their colours) and a red sphere at ``r_t`` for every obstacle collision at time ``t``."""
    up = SceneUpdate()
    e = up.entities.add(id="path", frame_id=FRAME)
    e.timestamp.FromNanoseconds(timestamp_ns)
    for k, v in info.items():
        e.metadata.append(KeyValuePair(key=k, value=str(v)))
    colours = ((0.1, 0.3, 0.9),) if batch.robots == 1 else TEAM_COLOURS
    for r in range(batch.robots):
        n = int(batch.robot_steps[i, r])
        positions = batch.robot_positions[i, r, : n + 1]
        e.lines.add(
            type=LinePrimitive.LINE_STRIP,
            pose=_pose(),
            thickness=2,
            scale_invariant=True,
            points=[_pt(x, y, 0.3) for x, y in positions.tolist()],
            color=_color(*colours[r % len(colours)]),
        )
        for t in (np.flatnonzero(batch.robot_collided[i, r, :n]) + 1).tolist():
            x, y = positions[t]
            e.spheres.add(
                pose=_pose(float(x), float(y), 0.5), size=Vector3(x=2.5, y=2.5, z=2.5), color=_color(0.9, 0.0, 0.0)
            )
    return up
