"""The Foxglove ``/world`` scene: every obstacle drawn, polygons triangulated exactly."""

from __future__ import annotations

import numpy as np
import pytest
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from mcap.reader import make_reader
from test_log import small_world, synthetic_batch, write_synthetic

from pathplan_cli.runlog import log_files
from pathplan_cli.runlog.scenes import triangulate


def _area(pts) -> float:
    p = np.asarray(pts, float)
    x, y = p[:, 0], p[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def _triangle_points(tri) -> list[tuple[float, float]]:
    return [(p.x, p.y) for p in tri.points]


def test_world_scene_has_every_obstacle(tmp_path):
    write_synthetic(tmp_path, [synthetic_batch(5, 0)])
    with open(log_files(tmp_path)[0], "rb") as fh:
        (msg,) = [m for _s, _c, m in make_reader(fh).iter_messages(topics=["/world"])]
    up = SceneUpdate.FromString(msg.data)
    ents = {e.id: e for e in up.entities}
    # polygonal obstacles (the rectangle, then the polygon) first, then the disc
    assert set(ents) == {"walls", "obstacle/0", "obstacle/1", "obstacle/2", "start", "goal"}
    rect = ents["obstacle/0"]
    assert {(kv.key, kv.value) for kv in rect.metadata} == {("type", "polygon")}
    pts = _triangle_points(rect.triangles[0])
    assert len(pts) == 6 and set(pts) == {(25, 8), (32, 8), (32, 26), (25, 26)}
    assert sum(_area(pts[i : i + 3]) for i in range(0, 6, 3)) == 7 * 18
    assert len(rect.lines[0].points) == 4
    assert len(ents["obstacle/1"].triangles[0].points) == 3  # the 3-vertex polygon: one triangle
    disc = ents["obstacle/2"].cylinders[0]
    assert (disc.pose.position.x, disc.pose.position.y, disc.size.x) == (42.0, 30.0, 8.0)
    assert len(ents["walls"].lines[0].points) == 4
    assert small_world().obstacles[1].type == "circle"


@pytest.mark.parametrize(
    "poly",
    [
        [(0, 0), (10, 0), (10, 10), (5, 3), (0, 10)],  # concave, counter-clockwise
        [(0, 10), (5, 3), (10, 10), (10, 0), (0, 0)],  # the same, clockwise
        [(0, 0), (6, 0), (6, 6), (4, 6), (4, 2), (2, 2), (2, 6), (0, 6)],  # a U
        [(0, 0), (4, 0), (8, 0), (8, 4), (0, 4)],  # a collinear vertex
    ],
)
def test_triangulation_covers_the_polygon_exactly(poly):
    tris = triangulate(poly)
    assert len(tris) == len(poly) - 2
    assert all(len(set(t)) == 3 and all(0 <= k < len(poly) for k in t) for t in tris)
    assert sum(_area([poly[k] for k in t]) for t in tris) == pytest.approx(_area(poly))
