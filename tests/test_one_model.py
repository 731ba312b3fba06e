"""One planning model (docs/model.md section 13, "One model"): the weights of every robot step
selected by one rule (shared, per robot, per cell of a step field, per robot and cell), each
row's eligibility the gradient of the log joint policy, and the compiled loop the reference's."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from test_team_perrobot import CLOSE, EXACT, learn_both

from pathplan_cli.config import Experiment, load_experiment, load_world, parse
from pathplan_cli.core.field import cell_of
from pathplan_cli.core.team import TeamScene, team_rollout

ROOT = Path(__file__).resolve().parents[1]


def with_field(exp: Experiment, cells=(2, 2), **learning) -> Experiment:
    data = exp.model_dump(mode="json")
    data["objective"]["weight_field"] = {"kind": "step", "cells": list(cells)}
    data["learning"] = {**data["learning"], **learning}
    return parse(Experiment, data, "field.yaml")


def log_joint_policy(team: TeamScene, ep, rows: np.ndarray, T: float) -> float:
    """``ln pi`` of the recorded joint path with weights ``rows`` (robot rows, cells, terms): robot
    ``i`` at ``r`` plans with ``rows[i if per_robot else 0, cell(r)]``, states replayed from the record."""
    total = 0.0
    geo = team.robots[0].geometry
    for t in range(ep.steps):
        positions = np.array([rob.positions[min(t, rob.steps)] for rob in ep.robots])
        for i, rob in enumerate(ep.robots):
            if t >= rob.steps:
                continue
            r = positions[i]
            c = cell_of(float(r[0]), float(r[1]), geo.width, geo.height, *team.cells)
            v_prev = rob.velocities[t - 1] if t > 0 else team.robots[i].v0
            e_v = team.terms(i, r, v_prev, positions) @ rows[i if team.per_robot else 0, c]
            k = int(np.flatnonzero((team.candidates == rob.velocities[t]).all(axis=1))[0])
            z = -(e_v - e_v.min()) / T
            total += z[k] - np.log(np.exp(z).sum())
    return total


@pytest.mark.parametrize("per_robot", [False, True], ids=["field", "field-per-robot"])
def test_each_weight_rows_eligibility_is_the_gradient_of_the_log_joint_policy(per_robot):
    exp = with_field(load_experiment(ROOT / "experiments" / "team.yaml"), cells=(2, 1))
    team = dataclasses.replace(TeamScene.build(load_world("team_crossing"), exp), per_robot=per_robot)
    rng = np.random.default_rng(2)
    R = team.size if per_robot else 1
    rows = rng.uniform(0.6, 1.4, (R, team.n_cells, team.n_terms))
    T = 5.0
    ep = team_rollout(team, rows, T, exp.reward, rng.random(team.draws))
    assert ep.gradient.shape == rows.shape
    visited = {int(c) for rob in ep.robots for c in rob.cells}
    assert len(visited) >= 2  # the path crosses cells, so rows get different steps
    h = 1e-5
    fd = np.zeros_like(rows)
    for idx in np.ndindex(*rows.shape):
        d = np.zeros_like(rows)
        d[idx] = h
        fd[idx] = (log_joint_policy(team, ep, rows + d, T) - log_joint_policy(team, ep, rows - d, T)) / (2 * h)
    np.testing.assert_allclose(ep.gradient, fd, rtol=1e-5, atol=1e-6)
    for c in set(range(team.n_cells)) - visited:
        assert (ep.gradient[:, c] == 0).all()  # a cell no robot stood in learns nothing
    np.testing.assert_allclose(ep.gradient.reshape(-1, team.n_terms).sum(axis=0), ep.eligibility, rtol=1e-9, atol=1e-9)


def test_compiled_step_field_on_a_team_matches_the_reference_with_learning(world="team_swap"):
    exp = with_field(load_experiment(ROOT / "experiments" / "team.yaml"), epsilon=1e-3, seed=5)
    team = TeamScene.build(load_world(world), exp)
    (sa, ra), (sb, rb) = learn_both(team, exp, 20, chunk=8)
    assert sa.b.shape == (team.n_cells, team.n_terms)
    for a, b in zip(ra, rb, strict=True):
        for f in EXACT:
            assert np.array_equal(getattr(a, f)[: a.n], getattr(b, f)[: b.n]), f
        assert np.array_equal(a.robot_positions[: a.n], b.robot_positions[: b.n])
        for f in CLOSE:
            np.testing.assert_allclose(getattr(b, f)[: b.n], getattr(a, f)[: a.n], rtol=1e-9, atol=1e-9, err_msg=f)
    np.testing.assert_allclose(sb.b, sa.b, rtol=1e-9)
    assert len({tuple(np.round(row, 12)) for row in sa.b}) > 1  # the cells learned apart


def test_a_robot_alone_is_a_team_of_one():
    # the paper's world as a one-robot scene and as a team of one: the same episode, number for number
    exp = load_experiment(ROOT / "experiments" / "paper.yaml")
    from pathplan_cli.core.objective import Scene
    from pathplan_cli.core.team import rollout

    scene = Scene.build(load_world("fig1"), exp)
    u = np.random.default_rng(0).random(scene.draws)
    a = rollout(scene, np.array([1.0, 1.0, 1.0]), 5.0, exp.reward, u)
    b = team_rollout(TeamScene.alone(scene), np.array([1.0, 1.0, 1.0]), 5.0, exp.reward, u)
    assert b.R == a.R and np.array_equal(b.robots[0].positions, a.positions)
    assert np.array_equal(b.eligibility, a.eligibility) and b.min_robot_distance == np.inf
