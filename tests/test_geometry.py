"""``Dist`` (Eq. 5) and the swept clearance of a step, against exact geometry.

Every expected number below is worked out by hand (3-4-5 triangles, distances
to an edge or a corner). A last layer checks the vectorised segment clearance
against a slow reference: ``Dist`` is 1-Lipschitz, so its minimum over a
segment lies within ``h/2`` of its minimum over samples ``h`` apart.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import make_geometry

RECT = {"type": "rectangle", "min": [40, 40], "max": [60, 60]}
CIRCLE = {"type": "circle", "center": [50, 50], "radius": 5}
TRIANGLE = {"type": "polygon", "vertices": [[40, 40], [60, 40], [50, 60]]}
# A sliver 0.1 wide at y = 10 (x in [50.45, 50.55]): no lattice point is inside it.
SLIVER = {"type": "polygon", "vertices": [[50.4, 0.5], [50.6, 0.5], [50.5, 19.5]]}


def dist1(geo, p) -> float:
    return float(geo.dist(np.array([p], dtype=float))[0])


def seg1(geo, a, b) -> float:
    return float(geo.segment_clearance(np.array([a], dtype=float), np.array([b], dtype=float))[0])


# ----------------------------------------------------------------------- walls
@pytest.mark.parametrize(
    "p, expected",
    [
        ((3, 50), 3.0),  # nearest wall x = 0
        ((50, 97.5), 2.5),  # nearest wall y = 100
        ((50, 50), 50.0),  # centre of the room
        ((0, 50), 0.0),  # on a wall
        ((100, 100), 0.0),  # a corner of the arena
        ((-1, 50), 0.0),  # outside the arena
        ((50, 100.5), 0.0),
    ],
)
def test_dist_walls(p, expected):
    assert dist1(make_geometry(), p) == pytest.approx(expected, abs=1e-12)


def test_segment_clearance_walls():
    geo = make_geometry()
    # parallel to the wall x = 0 at distance 4: the whole segment is 4 away
    assert seg1(geo, (4, 30), (4, 70)) == pytest.approx(4.0)
    # a step toward a wall: the nearest point is the endpoint
    assert seg1(geo, (50, 50), (50, 90)) == pytest.approx(10.0)
    # leaving the arena: collision
    assert seg1(geo, (50, 95), (50, 105)) == 0.0
    # ending exactly on the wall touches it
    assert seg1(geo, (50, 95), (50, 100)) == 0.0


# ------------------------------------------------------------------- rectangle
@pytest.mark.parametrize(
    "p, expected",
    [
        ((50, 50), 0.0),  # inside
        ((40, 50), 0.0),  # on the left edge
        ((60, 60), 0.0),  # on a corner
        ((50, 65), 5.0),  # above the top edge
        ((33, 45), 7.0),  # left of the left edge
        ((63, 64), 5.0),  # 3-4-5 from the corner (60, 60)
        ((36, 37), 5.0),  # 3-4-5 from the corner (40, 40)
    ],
)
def test_dist_rectangle(p, expected):
    assert dist1(make_geometry([RECT]), p) == pytest.approx(expected, abs=1e-12)


def test_segment_cuts_rectangle_corner_is_a_collision():
    geo = make_geometry([RECT])
    a, b = (36, 54), (46, 64)  # the line y = x + 18 enters at (40, 58), leaves at (42, 60)
    assert dist1(geo, a) == pytest.approx(4.0)
    assert dist1(geo, b) == pytest.approx(4.0)
    assert seg1(geo, a, b) == 0.0
    assert bool(geo.collides(np.array([a], float), np.array([b], float))[0])


def test_segment_passing_rectangle_at_known_distance():
    geo = make_geometry([RECT])
    # parallel to the top edge, 5 above it
    assert seg1(geo, (30, 65), (70, 65)) == pytest.approx(5.0)
    # a diagonal past the corner (60, 60): both endpoints are 10 away, but the
    # midpoint (65, 65) is only 5*sqrt(2) away - the corner is the closest point
    assert dist1(geo, (60, 70)) == pytest.approx(10.0)
    assert dist1(geo, (70, 60)) == pytest.approx(10.0)
    assert seg1(geo, (60, 70), (70, 60)) == pytest.approx(5 * math.sqrt(2))
    assert not bool(geo.collides(np.array([[60, 70]], float), np.array([[70, 60]], float))[0])


def test_segment_inside_or_touching_rectangle():
    geo = make_geometry([RECT])
    assert seg1(geo, (45, 45), (55, 55)) == 0.0  # wholly inside: no edge crossed
    assert seg1(geo, (50, 65), (50, 60)) == 0.0  # ends on the edge
    assert seg1(geo, (30, 60), (70, 60)) == 0.0  # runs along the top edge
    assert seg1(geo, (55, 65), (65, 55)) == 0.0  # through the corner region
    assert seg1(geo, (50, 70), (50, 70)) == pytest.approx(10.0)  # zero-length step = Dist


# ---------------------------------------------------------------------- circle
@pytest.mark.parametrize(
    "p, expected",
    [
        ((50, 50), 0.0),  # centre
        ((52, 51), 0.0),  # inside
        ((55, 50), 0.0),  # on the circle
        ((53, 54), 0.0),  # on the circle (3-4-5)
        ((56, 58), 5.0),  # 10 from the centre
        ((50, 38), 7.0),
    ],
)
def test_dist_circle(p, expected):
    assert dist1(make_geometry([CIRCLE]), p) == pytest.approx(expected, abs=1e-12)


def test_segment_against_circle():
    geo = make_geometry([CIRCLE])
    # closest approach in the middle of the segment, at (50, 60): 10 - 5
    assert dist1(geo, (40, 60)) == pytest.approx(math.hypot(10, 10) - 5)
    assert seg1(geo, (40, 60), (60, 60)) == pytest.approx(5.0)
    # a chord through the disc with both endpoints outside
    assert dist1(geo, (40, 50)) == pytest.approx(5.0)
    assert seg1(geo, (40, 50), (60, 50)) == 0.0
    # tangent to the circle
    assert seg1(geo, (40, 55), (60, 55)) == pytest.approx(0.0, abs=1e-12)
    # closest point is an endpoint: the segment points away from the circle
    assert seg1(geo, (50, 62), (50, 80)) == pytest.approx(7.0)


# --------------------------------------------------------------------- polygon
@pytest.mark.parametrize(
    "p, expected",
    [
        ((50, 45), 0.0),  # inside
        ((50, 40), 0.0),  # on the bottom edge
        ((40, 40), 0.0),  # a vertex
        ((50, 60), 0.0),  # the apex
        ((55, 50), 0.0),  # on the right edge (midpoint of (60,40)-(50,60))
        ((50, 30), 10.0),  # below the bottom edge
        ((37, 36), 5.0),  # 3-4-5 from the vertex (40, 40)
        ((50, 63), 3.0),  # straight above the apex
        # off the right edge along its outward normal (2, 1)/sqrt(5), 5 away from (55, 50)
        ((55 + 2 * math.sqrt(5), 50 + math.sqrt(5)), 5.0),
    ],
)
def test_dist_polygon(p, expected):
    assert dist1(make_geometry([TRIANGLE]), p) == pytest.approx(expected, abs=1e-9)


def test_dist_polygon_either_winding_and_concave():
    cw = {"type": "polygon", "vertices": TRIANGLE["vertices"][::-1]}
    for p, expected in [((50, 45), 0.0), ((50, 30), 10.0), ((37, 36), 5.0)]:
        assert dist1(make_geometry([cw]), p) == pytest.approx(expected, abs=1e-12)
    # a U opening to the left: its mouth is free space, its arms are not
    u = {
        "type": "polygon",
        "vertices": [[40, 40], [60, 40], [60, 60], [40, 60], [40, 55], [55, 55], [55, 45], [40, 45]],
    }
    geo = make_geometry([u])
    assert dist1(geo, (45, 50)) == pytest.approx(5.0)  # inside the cup, 5 from both arms
    assert dist1(geo, (57, 50)) == 0.0  # in the bottom of the U
    assert dist1(geo, (45, 42)) == 0.0  # in the lower arm


def test_segment_crossing_thin_sliver():
    geo = make_geometry([SLIVER])
    a, b = (50, 10), (51, 10)  # one lattice step right across the sliver
    assert dist1(geo, a) > 0.4
    assert dist1(geo, b) > 0.4
    assert seg1(geo, a, b) == 0.0
    # the same step one unit above the apex is clear, by exactly 0.5
    assert seg1(geo, (50, 20), (51, 20)) == pytest.approx(0.5)


def test_segment_passing_polygon_vertex():
    geo = make_geometry([TRIANGLE])
    # horizontal line 3 above the apex (50, 60)
    assert seg1(geo, (30, 63), (70, 63)) == pytest.approx(3.0)
    # crossing the triangle with both endpoints clear
    assert seg1(geo, (30, 50), (70, 50)) == 0.0


# ------------------------------------------------------------------ robot size
def test_robot_radius_subtracts_from_clearance():
    for ob, p, seg, d in [
        (RECT, (50, 65), ((30, 65), (70, 65)), 5.0),
        (CIRCLE, (56, 58), ((40, 60), (60, 60)), 5.0),
        (TRIANGLE, (50, 30), ((30, 63), (70, 63)), 3.0),
    ]:
        point_d = dist1(make_geometry([ob]), p)
        seg_d = seg1(make_geometry([ob]), *seg)
        assert seg_d == pytest.approx(d)
        geo = make_geometry([ob], robot_radius=2)
        assert dist1(geo, p) == pytest.approx(point_d - 2)
        assert seg1(geo, *seg) == pytest.approx(d - 2)
    # clearance never goes negative: a robot bigger than the gap just touches
    geo = make_geometry([RECT], robot_radius=7)
    assert dist1(geo, (50, 65)) == 0.0
    assert seg1(geo, (30, 65), (70, 65)) == 0.0
    assert dist1(geo, (3, 50)) == 0.0  # walls too


def test_several_obstacles_take_the_nearest():
    geo = make_geometry([RECT, {"type": "circle", "center": [80, 20], "radius": 4}])
    assert dist1(geo, (80, 30)) == pytest.approx(6.0)  # circle 6, rectangle hypot(20, 10)
    assert dist1(geo, (50, 63)) == pytest.approx(3.0)  # rectangle
    assert dist1(geo, (95, 20)) == pytest.approx(5.0)  # the wall x = 100 beats the circle (11)


# ------------------------------------------------- fast path vs slow reference
def test_segment_clearance_matches_dense_sampling(rng):
    """min over the segment of Dist, bracketed by samples h apart (Dist is 1-Lipschitz)."""
    geo = make_geometry(
        [
            {"type": "rectangle", "min": [20, 60], "max": [35, 80]},
            {"type": "circle", "center": [70, 70], "radius": 8},
            {"type": "polygon", "vertices": [[40, 20], [70, 25], [45, 28]]},
            {"type": "polygon", "vertices": [[60, 45], [61, 45], [60.5, 58]]},
        ],
        robot_radius=0.5,
    )
    n = 300
    a = rng.uniform(-5, 105, size=(n, 2))
    b = a + rng.uniform(-20, 20, size=(n, 2))
    fast = geo.segment_clearance(a, b)
    m = 2001
    s = np.linspace(0, 1, m)
    for i in range(n):
        pts = a[i] + s[:, None] * (b[i] - a[i])
        sampled = geo.dist(pts).min()
        h = np.hypot(*(b[i] - a[i])) / (m - 1)
        assert sampled - h / 2 - 1e-9 <= fast[i] <= sampled + 1e-9, (a[i], b[i], fast[i], sampled)
    assert (fast == 0).any() and (fast > 0).any()
