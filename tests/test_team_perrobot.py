"""Per-robot weights for a team (``objective.weight_field: {kind: robot}``, docs/model.md section 13):
each row's eligibility against a finite difference, the compiled loop against the reference with
learning, the first update against the shared one, resume bit for bit, bad input refused."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from runs_helpers import invoke, refused

from pathplan_cli.config import Experiment, load_experiment, load_world, parse
from pathplan_cli.core.team import TeamScene, team_rollout
from pathplan_cli.fast import make_runner
from pathplan_cli.learn.reinforce import LearnerState, reference_chunk, run
from pathplan_cli.runlog import read_log

ROOT = Path(__file__).resolve().parents[1]
SWAP = ROOT / "worlds" / "teams" / "team_swap.yaml"
TEAM = ROOT / "experiments" / "team.yaml"


def per_robot(exp: Experiment, **learning) -> Experiment:
    data = exp.model_dump(mode="json")
    data["objective"]["weight_field"] = {"kind": "robot"}
    data["learning"] = {**data["learning"], **learning}
    return parse(Experiment, data, "per-robot.yaml")


def log_joint_policy(team: TeamScene, ep, b: np.ndarray, T: float) -> float:
    """``ln pi`` of the recorded joint trajectory at per-robot weights ``b`` (R, K): the sum over
    robots ``i`` and their steps of ``ln pi_i(v_i(t))`` with row ``i``, states replayed from the record."""
    total = 0.0
    for t in range(ep.steps):
        positions = np.array([rob.positions[min(t, rob.steps)] for rob in ep.robots])
        for i, rob in enumerate(ep.robots):
            if t >= rob.steps:
                continue
            v_prev = rob.velocities[t - 1] if t > 0 else team.robots[i].v0
            e_v = team.terms(i, positions[i], v_prev, positions) @ b[i]
            k = int(np.flatnonzero((team.candidates == rob.velocities[t]).all(axis=1))[0])
            z = -(e_v - e_v.min()) / T
            total += z[k] - np.log(np.exp(z).sum())
    return total


def test_each_rows_eligibility_is_the_gradient_of_the_log_joint_policy():
    exp = parse(
        Experiment,
        {"objective": {"L": 3, "weight_field": {"kind": "robot"},
                       "interaction": {"repulsion": {"L_rr": 4}, "attraction": {"d_0": 4}}}},
        "e",
    )  # fmt: skip
    team = TeamScene.build(load_world("team_together"), exp)
    assert team.per_robot
    b = np.array([[1.0, 0.8, 1.2, 0.5, 0.05], [0.7, 1.1, 0.9, 0.8, 0.02]])
    T = 5.0
    ep = team_rollout(team, b, T, exp.reward, np.random.default_rng(4).random(team.draws))
    assert ep.steps > 10 and np.abs(ep.robot_eligibility[:, 3:]).min() > 1e-3
    h = 1e-5
    fd = np.zeros_like(b)
    for i in range(b.shape[0]):
        for k in range(b.shape[1]):
            d = np.zeros_like(b)
            d[i, k] = h
            fd[i, k] = (log_joint_policy(team, ep, b + d, T) - log_joint_policy(team, ep, b - d, T)) / (2 * h)
    np.testing.assert_allclose(ep.robot_eligibility, fd, rtol=1e-5, atol=1e-6)
    assert not np.allclose(fd[0], fd[1])  # the rows' gradients differ: each robot's own steps
    np.testing.assert_allclose(ep.eligibility, ep.robot_eligibility.sum(axis=0), rtol=1e-12)
    for i, rob in enumerate(ep.robots):
        assert np.array_equal(rob.weights, b[i])


EXACT = ("steps", "robot_steps", "robot_arrived", "robot_collided", "pair_collided", "collided", "arrived")
CLOSE = ("R", "robot_R", "robot_min_clearance", "min_robot_distance", "eligibility", "b_before", "b_after")


def learn_both(team: TeamScene, exp: Experiment, n: int, chunk: int = 40):
    out = []
    for runner in (reference_chunk, make_runner(team)):
        rows: list = []
        state = run(team, exp, LearnerState.start(exp, team.size), n, runner=runner, chunk=chunk,
                    on_chunk=lambda batch, _s, rows=rows: rows.append(batch.copy()))  # fmt: skip
        out.append((state, rows))
    return out


@pytest.mark.parametrize("world", ["team_swap", "team_crossing", "team_circle"])
def test_compiled_per_robot_weights_match_the_reference_with_learning(world):
    exp = per_robot(load_experiment(TEAM), epsilon=1e-3, seed=3)
    team = TeamScene.build(load_world(world), exp)
    (sa, ra), (sb, rb) = learn_both(team, exp, 20, chunk=8)  # three chunks, the last one short
    assert sa.b.shape == (team.size, team.n_terms)
    for a, b in zip(ra, rb, strict=True):
        for f in EXACT:
            assert np.array_equal(getattr(a, f)[: a.n], getattr(b, f)[: b.n]), f
        for i in range(a.n):
            for r in range(a.robots):
                m = a.robot_steps[i, r]
                assert np.array_equal(a.robot_positions[i, r, : m + 1], b.robot_positions[i, r, : m + 1])
        for f in CLOSE:
            np.testing.assert_allclose(getattr(b, f)[: b.n], getattr(a, f)[: a.n], rtol=1e-9, atol=1e-9, err_msg=f)
    np.testing.assert_allclose(sb.b, sa.b, rtol=1e-9)
    np.testing.assert_allclose(sb.grad, sa.grad, rtol=1e-9, atol=1e-12)
    assert sa.baseline == pytest.approx(sb.baseline, rel=1e-12)
    # learning moved the rows apart: robot i's row learns from robot i's steps alone
    assert np.abs(sa.b - sa.b[0]).max() > 1e-4
    assert any(r.pair_collided[: r.n].any() for r in ra)  # the comparison saw robot-robot collisions


@pytest.mark.parametrize("runner_of", [lambda team: reference_chunk, make_runner], ids=["reference", "compiled"])
def test_equal_rows_first_update_summed_over_rows_is_the_shared_update(runner_of):
    """Every row at b0: the first episode is the shared team's, and its updates summed over the
    rows, eps * R * sum_i e_i, are the shared weights' update eps * R * sum_i e_i (batch 1, no baseline)."""
    shared = load_experiment(TEAM).model_copy(deep=True)
    shared = parse(Experiment, {**shared.model_dump(mode="json"), "learning": {"epsilon": 1e-3, "seed": 5}}, "e")
    rows = per_robot(shared)
    w = load_world("team_crossing")
    got = {}
    for name, exp in (("shared", shared), ("rows", rows)):
        team = TeamScene.build(w, exp)
        batches: list = []
        state = run(team, exp, LearnerState.start(exp, team.size), 1, runner=runner_of(team),
                    on_chunk=lambda batch, _s, batches=batches: batches.append(batch.copy()))  # fmt: skip
        got[name] = (state, batches[0])
    (s_sh, b_sh), (s_rw, b_rw) = got["shared"], got["rows"]
    b0 = np.array(shared.objective.initial_weights())
    assert s_rw.b.shape == (4, len(b0))
    assert np.array_equal(b_sh.robot_positions[:1], b_rw.robot_positions[:1])  # the same episode
    assert b_sh.R[0] == b_rw.R[0] and b_sh.R[0] > 0
    delta_rows = s_rw.b - b0
    np.testing.assert_allclose(delta_rows.sum(axis=0), s_sh.b - b0, rtol=1e-9, atol=1e-15)
    assert np.abs(delta_rows - delta_rows[0]).max() > 0  # and the rows' updates are not all the same


def test_a_team_of_one_with_per_robot_weights_is_the_shared_team_bit_for_bit():
    w = load_world(SWAP)
    one = w.model_copy(update={"robots": w.robots[:1]})
    shared = load_experiment(TEAM)
    rows = per_robot(shared)
    a = run(TeamScene.build(one, shared), shared, LearnerState.start(shared), 40, runner=reference_chunk)
    b = run(TeamScene.build(one, rows), rows, LearnerState.start(rows, 1), 40, runner=reference_chunk)
    assert b.b.shape == (1, 4) and a.b.tobytes() == b.b[0].tobytes()


@pytest.fixture
def per_robot_yaml(tmp_path) -> Path:
    data = yaml.safe_load(TEAM.read_text())
    data["objective"]["weight_field"] = {"kind": "robot"}
    data["learning"]["epsilon"] = 1e-4
    path = tmp_path / "per-robot.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_learn_per_robot_weights_resume_bit_for_bit_plan_and_evaluate_from_the_run(tmp_path, per_robot_yaml):
    whole, part = tmp_path / "whole", tmp_path / "part"
    args = ("--quiet", "--no-plots", "--checkpoint-every", 500)
    res = invoke("learn", SWAP, "-e", per_robot_yaml, "--episodes", 2000, "--out", whole, *args)
    assert res.exit_code == 0, res.output
    res = invoke("learn", SWAP, "-e", per_robot_yaml, "--episodes", 1000, "--out", part, *args)
    assert res.exit_code == 0, res.output
    res = invoke("learn", "--resume", part, "--episodes", 2000, *args)
    assert res.exit_code == 0, res.output
    wa, wb = (json.loads((d / "weights.json").read_text()) for d in (whole, part))
    assert wa["field"]["kind"] == "robot" and wa["field"]["robots"] == ["east", "west"]
    assert np.array(wa["field"]["final"]).shape == (2, 4)
    assert wa["field"]["final"] == wb["field"]["final"] and wa["final"] == wa["field"]["final"][0]
    assert wa["field"]["initial"] == [wa["initial"]] * 2
    ca, cb = (json.loads((d / "checkpoint.json").read_text()) for d in (whole, part))
    assert ca["b"] == cb["b"] and ca["grad"] == cb["grad"] and ca["rng"] == cb["rng"]
    la, lb = read_log(whole), read_log(part)
    assert la.R.tobytes() == lb.R.tobytes() and la.b_after.tobytes() == lb.b_after.tobytes()
    assert la.b_after[-1].tolist() == wa["field"]["final"][0][:3]  # the log records robot 0's row
    # plan and evaluate --from use every robot's row
    res = invoke("plan", "--from", whole, "-d", "--json")
    assert res.exit_code == 0, res.output
    doc = json.loads(res.output)
    assert doc["weights"] == wa["field"]["final"]
    res = invoke("evaluate", "--from", whole, "-n", "20", "--json")
    assert res.exit_code == 0, res.output
    assert json.loads(res.output)["learned"]["weights"] == wa["field"]["final"]


def test_plots_draw_the_learned_per_robot_paths(tmp_path, per_robot_yaml):
    out = tmp_path / "run"
    res = invoke("learn", SWAP, "-e", per_robot_yaml, "--episodes", 300, "--out", out, "--quiet")
    assert res.exit_code == 0, res.output
    assert (out / "fig6_path_learned.png").stat().st_size > 10_000
    assert not any(p.name.startswith("fig7") for p in out.iterdir())  # no map of cells: the cells are robots


def test_bad_per_robot_input_exits_2_naming_the_field(tmp_path, per_robot_yaml):
    data = yaml.safe_load(per_robot_yaml.read_text())
    # per-robot weights on a one-robot world (no robots:, no interaction terms)
    solo = yaml.safe_load((ROOT / "experiments" / "paper.yaml").read_text())
    solo["objective"]["weight_field"] = {"kind": "robot"}
    p = tmp_path / "solo.yaml"
    p.write_text(yaml.safe_dump(solo))
    refused(invoke("plan", ROOT / "worlds" / "fig1.yaml", "-e", p), "objective.weight_field", "fig1", "one robot")
    refused(invoke("learn", ROOT / "worlds" / "fig1.yaml", "-e", p, "--out", tmp_path / "r1"), "objective.weight_field")
    assert not (tmp_path / "r1").exists()
    # cells on a robot field
    for wf, words in (
        ({"kind": "robot", "cells": [2, 2]}, ["cells", "robot"]),
        ({"kind": "step"}, ["cells"]),
        ({"kind": "cell"}, ["kind"]),
    ):
        data["objective"]["weight_field"] = wf
        p.write_text(yaml.safe_dump(data))
        refused(invoke("plan", SWAP, "-e", p), str(p), *words)
    # a step field on a team, with and without interaction terms, plans (one model: the field is shared)
    for drop in (False, True):
        if drop:
            data["objective"].pop("interaction")
        data["objective"]["weight_field"] = {"kind": "step", "cells": [2, 2]}
        p.write_text(yaml.safe_dump(data))
        res = invoke("plan", SWAP, "-e", p, "--deterministic")
        assert res.exit_code == 0, res.output
