"""The bundled ``team_circle``: the antipodal circle, planned on the compiled team loop, and what
its header says the unlearned deterministic team does (``pathplan plan team_circle -e team -d``)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from runs_helpers import invoke

from pathplan_cli.config import load_experiment, load_world
from pathplan_cli.core.team import TeamScene
from pathplan_cli.fast import ChunkRunner
from pathplan_cli.learn.runner import runner_for


def test_every_goal_is_the_start_of_the_robot_opposite():
    w = load_world("team_circle")
    (disc,) = w.obstacles
    c = np.array(disc.center)
    starts = np.array([r.start for r in w.robots])
    goals = np.array([r.goal for r in w.robots])
    assert 6 <= len(w.robots) <= 8 and disc.type == "circle"
    np.testing.assert_allclose(np.hypot(*(starts - c).T), 24, atol=0.5)  # on one circle (half-unit lattice)
    assert np.array_equal(goals, 2 * c - starts)  # antipodal
    assert sorted(map(tuple, goals)) == sorted(map(tuple, starts))  # so each goal is another robot's start


def test_team_circle_plans_on_the_compiled_loop():
    e = load_experiment("team")
    runner, note = runner_for(TeamScene.build(load_world("team_circle"), e), e)
    assert note is None and isinstance(runner, ChunkRunner)


def test_the_deterministic_team_does_what_the_header_says():
    res = invoke("plan", "team_circle", "-e", "team", "--deterministic", "--json")
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    robots = {r["name"]: r for r in doc["robots"]}
    assert not any(r["arrived"] for r in robots.values()) and doc["collision_pairs"] == []
    assert not any(r["collision_steps"] for r in robots.values())
    assert doc["min_inter_robot_distance"] == pytest.approx(np.hypot(5, 3))
    at_10 = {n: r["trajectory"][10] for n, r in robots.items()}
    assert at_10["east"] == [40, 30] and at_10["north"] == [30, 40]  # 10 from the disc's centre
    for n in ("northeast", "northwest", "southwest", "southeast"):  # 7.07 from it: clearance 0.07
        assert np.hypot(at_10[n][0] - 30, at_10[n][1] - 30) == pytest.approx(np.hypot(5, 5))
    assert robots["west"]["trajectory"][-1] == [4, 30] and robots["south"]["trajectory"][-1] == [30, 4]
