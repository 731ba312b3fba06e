"""ORCA as a baseline (``pathplan evaluate --planner orca``): hand-checkable episodes, the log, a missing extra."""

from __future__ import annotations

import json
import math
import sys

import numpy as np
import pytest
from runs_helpers import invoke, refused, snapshot

from pathplan_cli.config import load_experiment, parse
from pathplan_cli.config.models import World
from pathplan_cli.runlog import read_log

TEAM = load_experiment("experiments/team.yaml")


def world(robots=None, **extra) -> World:
    data = {"name": "free", "arena": {"width": 60, "height": 60}, "candidates": {"v_max": 3, "step": 1}}
    data["max_steps"] = 60
    if robots is None:
        data.update(start=[10, 10], goal=[40, 40], goal_radius=1)
    else:
        data["robots"] = robots
    return parse(World, {**data, **extra}, "free.yaml")


def head_on() -> World:
    a = {"name": "east", "start": [10, 20], "goal": [50, 20], "goal_radius": 1, "robot_radius": 1}
    b = {"name": "west", "start": [50, 20], "goal": [10, 20], "goal_radius": 1, "robot_radius": 1}
    return world([a, b])


@pytest.fixture(scope="module")
def orca():
    pytest.importorskip("pyrvo")
    from pathplan_cli.baselines.orca import Orca

    return Orca


def test_a_robot_alone_goes_straight_to_its_goal_at_v_max(orca):
    w = world()  # (10, 10) -> (40, 40): 30 sqrt(2) = 42.43 away, arrival within 1 of it
    ep = orca(w, TEAM).episode(None).robots[0]
    steps = np.diff(ep.positions, axis=0)
    lengths = np.hypot(steps[:, 0], steps[:, 1])
    assert ep.arrived and ep.arrival_time == math.ceil((30 * math.sqrt(2) - 1) / 3) == 14
    assert np.allclose(lengths[:-1], 3.0, atol=1e-5) and lengths[-1] <= 3.0 + 1e-9
    direction = steps / lengths[:, None]
    assert np.allclose(direction, np.sqrt(0.5), atol=1e-5)  # every step along the diagonal
    assert ep.collision_steps == () and ep.min_clearance > 0


def test_two_robots_head_on_in_free_space_pass_without_contact_and_both_arrive(orca):
    w = head_on()
    runner = orca(w, TEAM)
    rng = np.random.default_rng(3)
    episodes = [runner.episode(None)] + [runner.episode(rng.random(runner.scene.draws)) for _ in range(5)]
    for ep in episodes:
        assert ep.arrived and ep.pair_collisions == ()
        assert ep.min_robot_distance > 2.0  # the two discs (radius 1) never touch
        assert all(not r.collision_steps for r in ep.robots)
        for r in ep.robots:  # never faster than v_max
            assert np.hypot(*np.diff(r.positions, axis=0).T).max() <= 3.0 + 1e-9


def test_the_log_round_trips_through_replay(orca, tmp_path):
    out = tmp_path / "orca"
    res = invoke("evaluate", "team_swap", "-e", "team", "--planner", "orca", "-n", 30, "-o", out, "--json")
    assert res.exit_code == 0, res.output
    doc = json.loads(res.output)
    log = read_log(out)
    assert list(log.index) == list(range(30))
    assert np.isclose(log.R.mean(), doc["stochastic"]["R"])  # the table's episodes are the log's
    assert np.isnan(log.b_after).all() and (log.eligibility == 0).all()  # ORCA has no weights
    rep = invoke("replay", out, "-k", 7, "--json")
    assert rep.exit_code == 0, rep.output
    ep = json.loads(rep.output)["episode"]
    runner = orca(log.world, log.experiment)
    u = np.random.default_rng(doc["seed"]).random((30, runner.scene.draws))[7]  # the chunk's row 7
    again = runner.episode(u)
    assert np.allclose(ep["trajectory"], again.robots[0].positions)
    assert ep["R"] == pytest.approx(again.R)


def test_a_missing_pyrvo_is_exit_2_naming_the_extra_and_creates_nothing(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "pyrvo", None)  # import pyrvo raises ImportError
    before = snapshot(tmp_path)
    res = invoke("evaluate", "team_swap", "-e", "team", "--planner", "orca", "-n", 5, "-o", tmp_path / "run")
    refused(res, "pyrvo", "pathplan[baselines]")
    assert snapshot(tmp_path) == before and not (tmp_path / "run").exists()


def test_orca_refuses_weights(tmp_path):
    refused(invoke("evaluate", "--planner", "orca", "--weights", "1,1,1"), "--planner orca", "--weights")
    refused(invoke("evaluate", "--out", tmp_path / "x"), "--out", "--planner orca")
    assert not (tmp_path / "x").exists()
    (tmp_path / "x").mkdir()
    (tmp_path / "x" / "notes.txt").write_text("mine")
    before = snapshot(tmp_path)
    refused(invoke("evaluate", "--planner", "orca", "--out", tmp_path / "x"), "--out", "not an empty directory")
    assert snapshot(tmp_path) == before


def test_teamwalk_moves_off_the_lattice_and_two_arrived_robots_are_no_longer_tested():
    """docs/model.md section 13: a pair is tested on the steps on which one of the two moves."""
    from pathplan_cli.core.team import TeamScene
    from pathplan_cli.core.team_walk import TeamWalk

    robots = [
        {"name": "a", "start": [10, 10], "goal": [20, 10], "goal_radius": 0.5, "robot_radius": 1},
        {"name": "b", "start": [10, 13], "goal": [21.5, 10], "goal_radius": 0.5, "robot_radius": 1},
        {"name": "c", "start": [10, 40], "goal": [50, 40], "goal_radius": 0.5, "robot_radius": 1},
    ]
    w = world(robots, candidates={"v_max": 20, "step": 1})
    walk = TeamWalk(TeamScene.build(w, TEAM))
    walk.move({0: np.array([10.0, 0.0]), 1: np.array([11.5, -3.0]), 2: np.array([0.3, 0.0])})  # off the lattice
    assert np.allclose(walk.walks[1].r, [21.5, 10]) and walk.live == [2]  # a and b arrived, 1.5 apart
    closest = walk.min_distance  # on their way in: 1.34 (the segments' closest approach)
    for _ in range(3):
        walk.move({2: np.array([0.5, 0.0])})
    assert walk.pair_collisions == [(0, 1, 1)]  # counted on the step they touched, not on the three after
    assert walk.min_distance == closest and np.isclose(closest, np.sqrt(1.8))
