"""The lower bound on arrival time: the fewest steps on the candidate lattice (``worldgen.lattice.arrival_bound``)."""

from __future__ import annotations

import math

import numpy as np

from pathplan_cli.config import load_experiment, load_world, parse
from pathplan_cli.config.models import World
from pathplan_cli.core.objective import Scene
from pathplan_cli.learn.evaluate import episodes_at
from pathplan_cli.worldgen.lattice import arrival_bound


def wall_world() -> World:
    """v_max = 1, step 1: the moves are the four unit steps (and standing). A box x 4..6, y 0..8
    leaves only the row y = 9 free above it (y = 8 is on the box, y = 10 the wall)."""
    return parse(
        World,
        {
            "name": "wall",
            "arena": {"width": 10, "height": 10},
            "start": [1, 5],
            "goal": [9, 5],
            "goal_radius": 0,
            "candidates": {"v_max": 1, "step": 1},
            "max_steps": 40,
            "obstacles": [{"type": "rectangle", "min": [4, 0], "max": [6, 8]}],
        },
        "wall.yaml",
    )


def test_the_bound_is_a_hand_count_on_a_tiny_world():
    # 4 up to y = 9, 8 across, 4 down: no shorter way round the box with unit moves
    assert arrival_bound(wall_world()) == 16
    free = wall_world().model_copy(update={"obstacles": []})
    assert arrival_bound(free) == 8  # straight across
    fast = parse(World, {**free.model_dump(mode="json"), "candidates": {"v_max": 3, "step": 1}, "goal_radius": 1}, "f")
    assert arrival_bound(fast) == math.ceil((8 - 1) / 3)  # 3 steps of 3 along the x axis reach within 1


def test_a_robot_that_cannot_arrive_has_no_bound():
    shut = wall_world().model_dump(mode="json")
    shut["obstacles"] = [{"type": "rectangle", "min": [4, 0], "max": [6, 10]}]
    assert arrival_bound(parse(World, shut, "shut.yaml")) is None


def test_no_collision_free_episode_of_the_planner_arrives_faster_than_the_bound():
    """A collision may cut a corner (the bound forbids it), so the property is over collision-free episodes."""
    w = load_world("fig1")
    e = load_experiment("experiments/paper.yaml")
    bound = arrival_bound(w)
    scene = Scene.build(w, e)
    fastest = []
    for b in ([1.0, 1.0, 1.0], [3.0, 0.5, 1.0]):
        rows = episodes_at(scene, e, np.array(b), 200, seed=1)
        clean = rows["arrived"] & ~rows["collided"]
        assert clean.sum() > 0
        fastest.append(int(rows["steps"][clean].min()))
    assert min(fastest) >= bound, (fastest, bound)
    assert min(fastest) <= bound + 2  # and not a loose bound: the planner comes within 2 steps of it


def test_a_teams_makespan_bound_is_its_slowest_robot_alone():
    from pathplan_cli.cli.team import lower_bounds

    data = wall_world().model_dump(mode="json")
    for k in ("start", "goal", "goal_radius", "initial_velocity", "robot_radius"):
        data.pop(k, None)
    data["robots"] = [
        {"name": "round", "start": [1, 5], "goal": [9, 5], "goal_radius": 0},  # round the box: 16
        {"name": "above", "start": [1, 9], "goal": [9, 9], "goal_radius": 0},  # along y = 9: 8
    ]
    assert lower_bounds(parse(World, data, "team.yaml")) == {"robots": [16, 8], "makespan": 16}
