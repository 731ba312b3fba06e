"""Every bundled world plans somewhere, and does what its description says.

From rest at b1 = b2, a step straight at the goal scores E_goal + E_smth = 0,
the same as standing still, so a world with neither an initial velocity nor a
start near a wall leaves the deterministic robot where it began. These tests
run the deterministic path (argmin at every step) at the weights of the
bundled experiment, which is what ``pathplan plan WORLD --deterministic`` shows.
"""

import json
import re

import numpy as np
import pytest
from conftest import EXPERIMENTS, REPO, WORLDS
from typer.testing import CliRunner

from pathplan_cli import config
from pathplan_cli.cli.app import app
from pathplan_cli.core.objective import Scene
from pathplan_cli.learn.evaluate import deterministic

EXPERIMENT = REPO / "experiments" / "paper.yaml"
MIN_TRAVEL = 20.0  # world units; "moves" means more than a couple of steps' worth


def path_at(world_name: str, weights=None):
    world = config.load_world(REPO / "worlds" / f"{world_name}.yaml")
    exp = config.load_experiment(EXPERIMENT)
    b = np.array(exp.objective.weights if weights is None else weights, float)
    return world, deterministic(Scene.build(world, exp), exp, b)


def travel(positions: np.ndarray) -> float:
    return float(np.hypot(*np.diff(positions, axis=0).T).sum())


def test_the_bundled_experiment_is_the_one_used_here():
    assert EXPERIMENT in EXPERIMENTS


@pytest.mark.parametrize("path", WORLDS, ids=[p.stem for p in WORLDS])
def test_deterministic_robot_moves(path):
    world, ep = path_at(path.stem)
    assert travel(ep.positions) > MIN_TRAVEL, f"{world.name}: the deterministic robot stays near its start"
    assert world.description, f"{world.name}: no description"


@pytest.mark.parametrize("name", [p.stem for p in WORLDS])
def test_plan_by_bundled_name_moves(name):
    res = CliRunner().invoke(app, ["plan", name, "--deterministic", "--json"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert doc["mode"] == "deterministic"
    assert travel(np.array(doc["trajectory"])) > MIN_TRAVEL


# --------------------------------------------------------------------------- narrow_passage
def gap_of(world):
    """``(x0, x1, y0, y1)``: the wall's x extent and the gap between its two rectangles."""
    lower, upper = sorted(world.obstacles, key=lambda r: r.min[1])
    assert (lower.min[0], lower.max[0]) == (upper.min[0], upper.max[0])
    return lower.min[0], lower.max[0], lower.max[1], upper.min[1]


def crossings(positions: np.ndarray, x: float) -> list[float]:
    """``y`` wherever the polyline crosses the vertical line at ``x``."""
    ys = []
    for (xa, ya), (xb, yb) in zip(positions[:-1], positions[1:]):
        if (xa - x) * (xb - x) <= 0 and xa != xb:
            ys.append(ya + (yb - ya) * (x - xa) / (xb - xa))
    return ys


def test_narrow_passage_goes_through_the_gap_close_to_its_corner():
    world, ep = path_at("narrow_passage")
    x0, x1, y0, y1 = gap_of(world)
    assert (x0, x1, y0, y1) == (75, 85, 40, 60)
    p = ep.positions
    assert p[0, 0] < x0 and p[-1, 0] > x1
    for x in (x0, (x0 + x1) / 2, x1):
        ys = crossings(p, x)
        assert ys and all(y0 < y < y1 for y in ys), (x, ys)
    # what the description states: arrives at step 13, no collision, clearance 6.8
    assert ep.arrived and ep.arrival_time == 13
    assert ep.collision_steps == ()
    assert ep.min_clearance == pytest.approx(6.8, abs=0.01)
    assert ep.min_clearance < (y1 - y0) / 2  # not through the gap's middle


def test_narrow_passage_more_clearance_weight_stops_short_of_the_wall():
    world, ep = path_at("narrow_passage", weights=(1.0, 1.0, 1.2))
    x0 = gap_of(world)[0]
    assert not ep.arrived
    assert ep.positions[-1].tolist() == [x0 - 15, 40]  # L = 15 in front of the wall
    assert ep.positions[:, 0].max() <= x0 - 15


# --------------------------------------------------------------------------- u_trap
CUP = (70, 90, 50, 100)  # the U's inside: x 70..90 (open at x = 70), y 50..100


def in_cup(p: np.ndarray) -> np.ndarray:
    x0, x1, y0, y1 = CUP
    return (p[:, 0] > x0) & (p[:, 0] < x1) & (p[:, 1] > y0) & (p[:, 1] < y1)


def test_u_trap_cup_is_where_the_file_says():
    world = config.load_world(REPO / "worlds" / "u_trap.yaml")
    (poly,) = world.obstacles
    xs, ys = zip(*poly.vertices)
    assert (min(xs), max(xs), min(ys), max(ys)) == (70, 100, 40, 110)
    assert {(70, 50), (90, 50), (90, 100), (70, 100)} <= set(poly.vertices)
    assert world.start[0] < CUP[0] < world.goal[0]


def test_u_trap_walks_into_the_cup_and_stays():
    world, ep = path_at("u_trap")
    p = ep.positions
    inside = in_cup(p)
    assert inside.any()
    first = int(np.argmax(inside))
    assert inside[first:].all(), "left the cup again"
    # what the description states: stuck at (75, 75) from step 5, 15 from the back wall, until the timeout
    assert np.all(p[5:] == [75, 75])
    assert CUP[1] - p[-1, 0] == 15
    assert not ep.arrived and ep.steps == world.max_steps
    assert ep.collision_steps == ()
    assert ep.min_clearance == pytest.approx(15.0)


# --------------------------------------------------------------------------- fig1
def test_fig1_cuts_the_box_corner_at_time_15():
    world, ep = path_at("fig1")
    assert "time 15" in world.description
    assert ep.collision_steps == (15,)
    box = next(o for o in world.obstacles if o.type == "rectangle")
    a, b = ep.positions[14], ep.positions[15]  # the segment of step 15; both endpoints outside the box
    for p in (a, b):
        assert not (box.min[0] <= p[0] <= box.max[0] and box.min[1] <= p[1] <= box.max[1])
    assert ep.arrived and ep.arrival_time == 21


def test_team_swap_corridor_is_as_wide_as_its_description_says():
    world = config.load_world(REPO / "worlds" / "teams" / "team_swap.yaml")
    below, above = world.obstacles
    width = float(re.search(r"corridor (\d+) wide", world.description).group(1))
    assert above.min[1] - below.max[1] == width  # the free band between the two walls
