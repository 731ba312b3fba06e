"""The compiled deterministic (argmin) rollout, ChunkRunner.deterministic, against the NumPy
reference learn.evaluate.deterministic: the same path step for step on the bundled worlds,
generated suite worlds, the kernel tests' small worlds, and weights from b0 to a robot that
leaves the arena (b3 < 0)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pathplan_cli import config
from pathplan_cli.config import World
from pathplan_cli.core.objective import Scene
from pathplan_cli.core.team import TeamScene, team_rollout
from pathplan_cli.errors import PathplanError
from pathplan_cli.fast import make_runner
from pathplan_cli.learn.evaluate import deterministic
from tests.test_kernels import HALF, SMALL, THIN

REPO = Path(__file__).resolve().parent.parent
EXP = config.load_experiment(REPO / "experiments" / "paper.yaml")

WEIGHTS = np.array(
    [
        [1.0, 1.0, 1.0],  # b0: the paper's Fig. 5
        [1.7, 0.9, 2.2],  # learned on fig1
        [1.4, 0.05, 1.8],  # a small b2: long straight moves
        [0.8, 2.5, 0.6],
        [3.0, 1.0, 10.0],
        [1.0, 1.0, -0.5],  # b3 < 0: obstacles attract, the robot may leave the arena (off the table)
        [1.0, 0.0, 0.0],
    ]
)

BUNDLED = ["fig1", "narrow_passage", "u_trap", "box_and_door"]
SUITE = [f"suite-{i:03d}" for i in (0, 7, 19, 33, 48)]


def _world(name: str) -> World:
    if name.startswith("suite-"):
        return config.load_world(REPO / "worlds" / "suite" / f"{name}.yaml")
    if name in ("small", "half", "thin"):
        return config.parse(World, {"small": SMALL, "half": HALF, "thin": THIN}[name], "test")
    return config.load_world(REPO / "worlds" / f"{name}.yaml")


def _assert_same_path(batch, i, ref):
    n = ref.steps
    assert int(batch.steps[i]) == n
    assert np.array_equal(batch.positions[i, : n + 1], ref.positions)
    assert np.array_equal(batch.velocities[i, :n], ref.velocities)
    assert batch.collision_steps(i) == list(ref.collision_steps)
    assert bool(batch.arrived[i]) == ref.arrived and batch.arrival_time(i) == ref.arrival_time
    assert batch.min_clearance[i] == pytest.approx(ref.min_clearance, rel=1e-12, abs=1e-12)
    for k in ("R", "R_time", "R_dist"):
        assert getattr(batch, k)[i] == pytest.approx(getattr(ref, k), rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("name", BUNDLED + SUITE + ["small", "half", "thin"])
def test_compiled_argmin_path_is_the_reference_path(name):
    scene = Scene.build(_world(name), EXP)
    batch = make_runner(scene).deterministic(EXP, WEIGHTS)
    assert batch.n == len(WEIGHTS)
    assert np.array_equal(batch.b_before[: batch.n], WEIGHTS)
    assert np.isnan(batch.eligibility[: batch.n]).all()  # not computed, and not a misleading 0
    for i, b in enumerate(WEIGHTS):
        _assert_same_path(batch, i, deterministic(scene, EXP, b))


def test_fig1_at_b0_is_the_papers_fig5_path():
    # an independent fact about the bundled world (docs/world-search.md): a corner cut at t = 15, arrival at 21
    scene = Scene.build(_world("fig1"), EXP)
    batch = make_runner(scene).deterministic(EXP, [1.0, 1.0, 1.0])
    assert batch.collision_steps(0) == [15] and batch.arrival_time(0) == 21


def test_random_weights_on_a_generated_world():
    scene = Scene.build(_world("suite-011"), EXP)
    B = np.random.default_rng(3).uniform([0.2, 0.0, 0.2], [3.0, 2.0, 4.0], size=(40, 3))
    batch = make_runner(scene).deterministic(EXP, B)
    for i, b in enumerate(B):
        _assert_same_path(batch, i, deterministic(scene, EXP, b))


def test_overflowing_weights_are_refused_like_the_reference():
    scene = Scene.build(_world("small"), EXP)
    with pytest.raises(PathplanError, match="overflows"):
        deterministic(scene, EXP, np.array([1e308, 1e308, 1e308]))
    with pytest.raises(PathplanError, match="not finite for 1 of 2"):
        make_runner(scene).deterministic(EXP, [[1.0, 1.0, 1.0], [1e308, 1e308, 1e308]])


def test_argmin_on_a_weight_field_and_on_teams_is_the_reference_path():
    # the argmin is a mode of the one loop: per-cell rows on a field, and every robot of a team
    exp = config.with_overrides(EXP, weight_field={"cells": [2, 2]})
    scene = Scene.build(_world("fig1"), exp)
    field = np.random.default_rng(5).uniform([0.5, 0.0, 0.5], [3.0, 2.0, 3.0], size=(2, 4, 3))
    batch = make_runner(scene).deterministic(exp, field)
    for i, b in enumerate(field):
        _assert_same_path(batch, i, deterministic(scene, exp, b))
    assert len(set(batch.steps[:2].tolist())) > 1 or not np.array_equal(batch.positions[0], batch.positions[1])
    team_exp = config.load_experiment(REPO / "experiments" / "team.yaml")
    for name in ("team_swap", "team_crossing"):
        team = TeamScene.build(config.load_world(name), team_exp)
        b = np.array(team_exp.objective.initial_weights())
        got = make_runner(team).deterministic(team_exp, b)
        ref = team_rollout(team, b, team_exp.policy.temperature, team_exp.reward)
        for r, ep in enumerate(ref.robots):
            n = ep.steps
            assert got.robot_steps[0, r] == n and got.robot_arrived[0, r] == ep.arrived
            assert np.array_equal(got.robot_positions[0, r, : n + 1], ep.positions)
            assert got.robot_R[0, r] == pytest.approx(ep.R, rel=1e-12)
        assert got.R[0] == pytest.approx(ref.R, rel=1e-12)
