"""The planar primitives on plain Python floats (config's use), where arrays hide edge cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pathplan_cli import planar

SQUARE_X, SQUARE_Y = [0.0, 4.0, 4.0, 0.0], [0.0, 0.0, 4.0, 4.0]  # two horizontal edges


@pytest.mark.parametrize(
    "p, a, b, expected",
    [
        ((1, 2), (0, 0), (3, 0), 2.0),  # foot of the perpendicular inside the segment
        ((-3, 4), (0, 0), (3, 0), 5.0),  # nearest is the end a
        ((6, 4), (0, 0), (3, 0), 5.0),  # nearest is the end b
        ((3, 4), (0, 0), (0, 0), 5.0),  # a degenerate segment is a point
        ((2, 0), (0, 0), (3, 0), 0.0),  # on the segment
    ],
)
def test_point_segment_distance_on_floats(p, a, b, expected):
    args = [float(c) for c in (*p, *a, *b)]
    assert planar.point_segment_distance(*args) == pytest.approx(expected, abs=1e-15)


@pytest.mark.parametrize("p, inside", [((1, 1), True), ((5, 1), False), ((2, 5), False), ((-1, 2), False)])
def test_point_in_polygon_on_floats(p, inside):
    # the horizontal edges would divide by zero without the guard
    assert bool(planar.point_in_polygon(float(p[0]), float(p[1]), SQUARE_X, SQUARE_Y)) is inside


def test_floats_and_arrays_agree():
    rng = np.random.default_rng(7)
    pts = rng.uniform(-2, 6, size=(200, 2))
    arr = planar.point_segment_distance(pts[:, 0], pts[:, 1], 0.0, 0.0, 4.0, 3.0)
    one = [planar.point_segment_distance(float(x), float(y), 0.0, 0.0, 4.0, 3.0) for x, y in pts]
    assert arr.tolist() == one
    ins = planar.point_in_polygon(pts[:, 0], pts[:, 1], np.array(SQUARE_X), np.array(SQUARE_Y))
    assert ins.tolist() == [bool(planar.point_in_polygon(x, y, SQUARE_X, SQUARE_Y)) for x, y in pts.tolist()]
    assert math.isclose(planar.point_segment_distance(4.0, 3.0, 0.0, 0.0, 4.0, 3.0), 0.0)
