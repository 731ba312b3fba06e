"""`pathplan tune`: equal budgets, reproducibility, held-out scores that `evaluate` reproduces, bad input."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from runs_helpers import SMALL, invoke, refused, snapshot

from pathplan_cli import config
from pathplan_cli.analysis import tune_report
from pathplan_cli.errors import PathplanError
from pathplan_cli.learn import tuners
from pathplan_cli.learn.budget import Budget, BudgetExceeded
from pathplan_cli.learn.scoring import Worlds
from pathplan_cli.runs import tune as tn

SMALL2 = SMALL.replace("name: small", "name: small2").replace(
    "[28, 14], [34, 21], [27, 24]", "[24, 22], [33, 26], [26, 30]"
)
BLACK_BOX = ("random", "cma", "tpe")


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    d = tmp_path_factory.mktemp("tune")
    (d / "small.yaml").write_text(SMALL)
    (d / "small2.yaml").write_text(SMALL2)
    worlds = [config.load_world(d / "small.yaml"), config.load_world(d / "small2.yaml")]
    e = config.load_experiment("paper")
    return d, worlds, e, {1: Worlds(worlds[:1], e), 2: Worlds(worlds, e)}


def _tune(setup, method, budget, out, n_worlds=1, seed=0, **kw):
    d, worlds, e, prepared = setup
    spec = tn.Spec(method, budget, seed, n=kw.pop("n", 50), holdout=kw.pop("holdout", 200), **kw)
    return tn.tune(worlds[:n_worlds], e, spec, out, prepared=prepared[n_worlds], plots=False)


def _trace(out: Path) -> list[dict]:
    with open(out / "trace.csv") as f:
        return list(csv.DictReader(f))


def test_budget_refuses_to_be_exceeded():
    b = Budget(100)
    b.charge(60)
    assert b.can(40) and not b.can(41)
    with pytest.raises(BudgetExceeded):
        b.charge(41)
    assert b.used == 60
    b.charge(40)
    assert b.left == 0


@pytest.mark.parametrize("method", ["reinforce", *BLACK_BOX, "fixed"])
@pytest.mark.parametrize("n_worlds", [1, 2])
def test_the_budget_is_never_exceeded(setup, tmp_path, method, n_worlds):
    budget = 1075  # not a multiple of a score's cost, nor of a REINFORCE turn
    res = _tune(setup, method, budget, tmp_path / "t", n_worlds)
    rows = _trace(tmp_path / "t")
    assert res.used <= budget
    assert res.simulated == res.used  # counted by the runners themselves, held-out excluded
    if method == "fixed":
        assert res.used == 0 and rows == []
        return
    assert int(rows[-1]["episodes_used"]) == res.used
    used = [int(r["episodes_used"]) for r in rows]
    assert used == sorted(used) and used[-1] <= budget
    if method == "reinforce":
        assert res.used == budget
    else:  # every score costs n episodes on every world; the rest of the budget is left unused
        cost = 50 * n_worlds
        assert res.used == cost * len(rows) and budget - res.used < cost


@pytest.mark.parametrize("method", ["reinforce", *BLACK_BOX, "fixed"])
def test_the_same_seed_gives_the_same_result(setup, tmp_path, method):
    a = _tune(setup, method, 1200, tmp_path / "a", seed=3)
    b = _tune(setup, method, 1200, tmp_path / "b", seed=3)
    assert a.weights == b.weights and a.holdout == b.holdout
    assert (tmp_path / "a/trace.csv").read_bytes() == (tmp_path / "b/trace.csv").read_bytes()
    assert (tmp_path / "a/holdout.csv").read_bytes() == (tmp_path / "b/holdout.csv").read_bytes()
    if method != "fixed":
        c = _tune(setup, method, 1200, tmp_path / "c", seed=4)
        assert c.weights != a.weights


def test_reinforce_on_one_world_is_pathplan_learn_bit_for_bit(setup, tmp_path):
    d = setup[0]
    res = invoke("learn", d / "small.yaml", "-n", 2500, "--seed", 2, "--out", tmp_path / "run", "-q", "--no-plots")
    assert res.exit_code == 0, res.output
    learned = json.loads((tmp_path / "run/weights.json").read_text())["final"]
    assert _tune(setup, "reinforce", 2500, tmp_path / "t", seed=2).weights == learned


def test_black_box_returns_its_best_scored_candidate_and_stays_in_the_box(setup, tmp_path):
    for method in BLACK_BOX:
        res = _tune(setup, method, 1500, tmp_path / method, box=(0.1, 10.0))
        rows = _trace(tmp_path / method)
        scores = [float(r["score"]) for r in rows]
        w = np.array([[float(r[k]) for k in ("b1", "b2", "b3")] for r in rows])
        assert ((w >= 0.1) & (w <= 10.0)).all()
        assert res.weights == w[int(np.argmax(scores))].tolist()  # the first of equal best scores


def test_holdout_csv_starts_at_the_experiments_weights_and_ends_at_the_returned_ones(setup, tmp_path):
    res = _tune(setup, "cma", 4000, tmp_path / "t")
    with open(tmp_path / "t/holdout.csv") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["episodes_used"]) for r in rows] == [0, 1000, 3000, 4000]
    assert [float(rows[0][k]) for k in ("b1", "b2", "b3")] == [1.0, 1.0, 1.0]
    assert [float(rows[-1][k]) for k in ("b1", "b2", "b3")] == res.weights
    assert float(rows[-1]["R"]) == res.holdout["R"]


def test_checkpoints_and_tpe_trial_cap():
    assert tn.checkpoints(10_000) == [0, 1000, 3000, 10_000]
    assert tn.checkpoints(500) == [0, 500]
    assert tn.checkpoints(30_001) == [0, 1000, 3000, 10_000, 30_000, 30_001]
    assert tuners.get("tpe").episodes_per_eval(100, 10**6, 1) == 5000  # 200 trials
    assert tuners.get("tpe").episodes_per_eval(100, 10**4, 1) == 100
    assert tuners.get("cma").episodes_per_eval(100, 10**6, 1) == 100


def test_a_new_tuner_is_one_registered_class_that_the_checks_and_the_cli_read(setup, tmp_path, monkeypatch):
    """A tuner that tries the box's two corners, with a limit of its own: nothing else is edited."""
    monkeypatch.setattr(tuners, "REGISTRY", dict(tuners.REGISTRY))  # the registration ends with the test

    @tuners.register
    class Corners(tuners.Tuner):
        name = "corners"
        help = "the box's two corners"

        def __init__(self, box, x0, seed, names=None):
            self.left = [np.full(np.size(x0), box[0]), np.full(np.size(x0), box[1])]

        def ask(self, most):
            out, self.left = self.left[:most], self.left[most:]
            return out

        def tell(self, candidates, scores):
            pass

        @classmethod
        def limits(cls, budget, n, n_worlds, box, x0):
            super().limits(budget, n, n_worlds, box, x0)
            if budget > 2 * n * n_worlds:
                raise PathplanError(f"--budget {budget}: corners scores two candidates, at most {2 * n * n_worlds}")

    d = setup[0]
    args = ("tune", d / "small.yaml", "--method", "corners", "-n", 50, "--holdout", 100, "-q", "--no-plots")
    res = invoke(*args, "--budget", 100, "-o", tmp_path / "t")
    assert res.exit_code == 0, res.output
    rows = _trace(tmp_path / "t")
    assert [[float(r[k]) for k in ("b1", "b2", "b3")] for r in rows] == [[0.01] * 3, [100.0] * 3]
    doc = json.loads((tmp_path / "t/result.json").read_text())
    assert doc["method"] == "corners" and doc["used"] == doc["simulated"] == 100
    refused(invoke(*args, "--budget", 150, "-o", tmp_path / "u"), "--budget 150", "corners scores two")
    refused(invoke(*args, "--budget", 40, "-o", tmp_path / "u"), "--budget 40", "smaller than one evaluation")
    refused(
        invoke(*args[:3], "nope", "-o", tmp_path / "u"), "--method nope", "reinforce, random, cma, tpe, fixed, corners"
    )
    assert not (tmp_path / "u").exists()
    assert "corners (the box's two corners)" in tuners.help_text()


def _eval_R(world, exp, weights, n, seed) -> float:
    w = ",".join(repr(x) for x in weights)
    res = invoke("evaluate", world, "-e", exp, "--weights", w, "--episodes", n, "--seed", seed, "--json")
    assert res.exit_code == 0, res.output
    return json.loads(res.output)["stochastic"]["R"]["mean"]


def test_pathplan_evaluate_reproduces_the_held_out_score_exactly(setup, tmp_path):
    d = setup[0]
    res = invoke(
        "tune", d / "small.yaml", d / "small2.yaml", "--method", "random", "--budget", 400, "-n", 50,
        "--holdout", 300, "--seed", 5, "--out", tmp_path / "t", "-q", "--no-plots",
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    doc = json.loads((tmp_path / "t/result.json").read_text())
    assert doc["holdout"]["seed"] == 5 + tn.HOLDOUT_OFFSET
    per = [
        _eval_R(d / f, tmp_path / "t/experiment.yaml", doc["weights"], 300, doc["holdout"]["seed"])
        for f in ("small.yaml", "small2.yaml")
    ]
    assert per == [doc["holdout"]["per_world"][k]["R"] for k in ("small", "small2")]
    assert doc["holdout"]["R"] == float(np.mean(per))


def test_the_cli_writes_a_tune_directory_with_a_figure(setup, tmp_path):
    d = setup[0]
    res = invoke(
        "tune", d / "small.yaml", "--method", "tpe", "--budget", 300, "-n", 50, "--holdout", 100, "-o", tmp_path / "t"
    )
    assert res.exit_code == 0, res.output
    for f in (
        "tune.json",
        "trace.csv",
        "holdout.csv",
        "result.json",
        "fig_tune.png",
        "experiment.yaml",
        "worlds/00-small.yaml",
    ):
        assert (tmp_path / "t" / f).is_file(), f
    assert "held-out R" in res.output and "about" in res.output


@pytest.mark.parametrize(
    "args, words",
    [
        (["--method", "gradient"], ["--method gradient", "unknown method", "reinforce, random, cma, tpe"]),
        (["--method", "cma", "--budget", 40], ["--budget 40", "smaller than one evaluation"]),
        (["--method", "random", "--budget", 0], ["--budget 0"]),
        (["--method", "tpe", "--box", "1,1"], ["--box 1,1", "empty or inverted"]),
        (["--method", "random", "--box", "10,0.1"], ["--box 10,0.1", "empty or inverted"]),
        (["--method", "random", "--box", "-1,10"], ["--box -1,10"]),
        (["--method", "random", "--box", "a,b"], ["--box a,b", "LO,HI"]),
        (["--method", "cma", "--box", "2,10"], ["--box 2,10", "outside"]),
        (["--method", "random", "--episodes-per-eval", 0], ["--episodes-per-eval 0", "at least 1"]),
        (["--method", "random", "--holdout", 1], ["--holdout 1"]),
        (["--method", "random", "--holdout", 10**8], ["--holdout 100000000", "at most 10,000,000"]),
        (["--method", "random", "--budget", 10**10], ["--budget 10000000000", "at most 1,000,000,000"]),
        (["--method", "random", "--workers", 0], ["--workers"]),
    ],
)
def test_bad_input_is_exit_2_naming_the_option_and_nothing_is_written(setup, tmp_path, args, words):
    d = setup[0]
    res = invoke(
        "tune",
        d / "small.yaml",
        "-n" if "--episodes-per-eval" not in args else "--quiet",
        *(["50"] if "--episodes-per-eval" not in args else []),
        *args,
        "-o",
        tmp_path / "t",
        "-q",
    )
    refused(res, *words)
    assert not (tmp_path / "t").exists()


def test_an_existing_tune_is_never_overwritten(setup, tmp_path):
    d = setup[0]
    args = ("tune", d / "small.yaml", "--method", "fixed", "--holdout", 100, "-o", tmp_path / "t", "-q", "--no-plots")
    assert invoke(*args).exit_code == 0
    before = snapshot(tmp_path / "t")
    refused(invoke(*args), f"--out {tmp_path / 't'}", "already holds a tune")
    assert snapshot(tmp_path / "t") == before


def test_episodes_to_95_percent_and_the_table_on_hand_built_tunes():
    curve_a = [(0, 4.0, 0.1), (1000, 8.0, 0.1), (3000, 9.6, 0.1), (10_000, 10.0, 0.1)]
    curve_b = [(0, 4.0, 0.1), (1000, 9.0, 0.1), (3000, 9.0, 0.1), (10_000, 9.0, 0.1)]
    assert tune_report.episodes_to(curve_a, 9.5) == 3000 and tune_report.episodes_to(curve_b, 9.5) is None
    tunes = [
        {"worlds": "w", "budget": 10_000, "method": "cma", "seed": 0, "R": 10.0, "wall": 2.0, "curve": curve_a},
        {"worlds": "w", "budget": 10_000, "method": "random", "seed": 0, "R": 9.0, "wall": 1.0, "curve": curve_b},
        {"worlds": "w", "budget": 10_000, "method": "random", "seed": 1, "R": 8.0, "wall": 3.0, "curve": curve_b},
    ]
    rows = {r["method"]: r for r in tune_report.summary_rows(tunes)}
    assert rows["cma"]["to95"] == (3000, 1, 1) and rows["random"]["to95"] == (None, 0, 2)
    md = tune_report.markdown(list(rows.values()))
    assert "| w | 10,000 | random | 8.50 ± 0.71 | - | not reached (0/2) | 2.0 |" in md


# ---------------------------------------------------------------- teams (docs/tuning.md, "Teams")
ROOT = Path(__file__).resolve().parents[1]
SWAP = ROOT / "worlds" / "teams" / "team_swap.yaml"


@pytest.fixture(scope="module")
def team(tmp_path_factory):
    """team_swap under experiments/team.yaml (the repulsion), with shared and with per-robot weights."""
    d = tmp_path_factory.mktemp("team")
    e = config.load_experiment(ROOT / "experiments" / "team.yaml")
    data = e.model_dump()
    data["objective"]["weight_field"] = {"kind": "robot"}
    per_robot = config.parse(config.Experiment, data, "per-robot")
    (d / "team.yaml").write_text(config.dump(e))
    (d / "per_robot.yaml").write_text(config.dump(per_robot))
    w = [config.load_world(SWAP)]
    return d, w, {"shared": (e, Worlds(w, e)), "per_robot": (per_robot, Worlds(w, per_robot))}


def _team_tune(team, kind, method, budget, out, seed=0, n=50, holdout=100):
    d, w, exps = team
    e, ws = exps[kind]
    return tn.tune(w, e, tn.Spec(method, budget, seed, n=n, holdout=holdout), out, prepared=ws, plots=False)


@pytest.mark.parametrize("kind", ["shared", "per_robot"])
@pytest.mark.parametrize("method", ["reinforce", *BLACK_BOX])
def test_a_team_tunes_every_weight_within_an_exact_budget(team, tmp_path, kind, method):
    """Every column of the team's weights (b_rep too), every robot's row with per-robot weights; the
    episodes charged equal the episodes the team's runners simulated."""
    budget = 1075
    res = _team_tune(team, kind, method, budget, tmp_path / "t")
    rows = _trace(tmp_path / "t")
    names = ["b1", "b2", "b3", "b_rep"]
    if kind == "per_robot":
        names = [f"{r}.{k}" for r in ("east", "west") for k in names]
    assert list(rows[0])[4:] == names
    assert res.simulated == res.used and res.used <= budget
    assert int(rows[-1]["episodes_used"]) == res.used
    b = np.array(res.weights)
    assert b.shape == ((2, 4) if kind == "per_robot" else (4,))
    assert not np.allclose(b.ravel()[3::4], 1.0)  # b_rep moved from the experiment's 1
    if method == "reinforce":
        assert res.used == budget
    else:
        assert res.used == 50 * len(rows) and budget - res.used < 50
        assert b.ravel().tolist() == [float(rows[int(np.argmax([float(r["score"]) for r in rows]))][k]) for k in names]
    doc = json.loads((tmp_path / "t/result.json").read_text())
    assert doc["weight_names"] == names and doc["weights"] == res.weights
    stats = doc["holdout"]["per_world"]["team_swap"]["team"]
    assert stats["R"] == doc["holdout"]["R"] and stats["episodes"] == 100
    assert doc["holdout"]["collision_rate"] >= max(
        stats["robot_robot_collision_rate"], stats["robot_obstacle_collision_rate"]
    )


@pytest.mark.parametrize("kind", ["shared", "per_robot"])
def test_reinforce_on_a_team_is_pathplan_learn_bit_for_bit(team, tmp_path, kind):
    d = team[0]
    exp = d / ("team.yaml" if kind == "shared" else "per_robot.yaml")
    res = invoke("learn", SWAP, "-e", exp, "-n", 2000, "--seed", 2, "--out", tmp_path / "run", "-q", "--no-plots")
    assert res.exit_code == 0, res.output
    w = json.loads((tmp_path / "run/weights.json").read_text())
    learned = w["field"]["final"] if kind == "per_robot" else w["final"]
    assert _team_tune(team, kind, "reinforce", 2000, tmp_path / "t", seed=2).weights == learned


def test_a_teams_held_out_metrics_are_what_evaluate_reports(team, tmp_path):
    """result.json's team metrics are `pathplan evaluate`'s at the tuned weights, seed and episodes."""
    res = _team_tune(team, "shared", "random", 400, tmp_path / "t", seed=5, holdout=300)
    doc = json.loads((tmp_path / "t/result.json").read_text())
    b = doc["weights"]
    data = config.load_experiment(tmp_path / "t/experiment.yaml").model_dump()
    data["objective"]["weights"] = b[:3]
    data["objective"]["interaction"]["repulsion"]["weight"] = b[3]
    (tmp_path / "tuned.yaml").write_text(config.dump(config.parse(config.Experiment, data, "tuned")))
    out = invoke("evaluate", SWAP, "-e", tmp_path / "tuned.yaml", "-n", 300, "--seed", res.spec.held_seed, "--json")
    assert out.exit_code == 0, out.output
    ev = json.loads(out.output)  # one weight vector: flat (docs/cli.md, evaluate --json)
    assert ev["weights"] == b
    assert ev["stochastic"] == doc["holdout"]["per_world"]["team_swap"]["team"]
    assert ev["stochastic"]["R"] == doc["holdout"]["R"]


def test_per_robot_weights_on_worlds_of_different_teams_are_refused(team, tmp_path):
    d = team[0]
    cross = ROOT / "worlds" / "teams" / "team_crossing.yaml"
    res = invoke("tune", SWAP, cross, "-e", d / "per_robot.yaml", "--method", "random", "--budget", 1000,
                 "-o", tmp_path / "t", "-q")  # fmt: skip
    refused(res, "objective.weight_field", "team_swap: 2 robots", "team_crossing: 4 robots")
    assert not (tmp_path / "t").exists()


def test_a_step_weight_field_is_tuned_cell_by_cell(setup, tmp_path):
    """A step field's every cell is a row of the tuned weights, as `learn --weight-field` learns them
    (REINFORCE bit for bit; the black-box tuners search every cell's three weights)."""
    d, worlds, e, _ = setup
    data = e.model_dump()
    data["objective"]["weight_field"] = {"kind": "step", "cells": [2, 2]}
    field = config.parse(config.Experiment, data, "field")
    ws = Worlds(worlds[:1], field)
    names = [f"c{c}.b{k}" for c in range(4) for k in (1, 2, 3)]
    assert ws.names == names and ws.x0.shape == (4, 3)
    res = tn.tune(worlds[:1], field, tn.Spec("reinforce", 2000, 2, n=50, holdout=100), tmp_path / "r", prepared=ws,
                  plots=False)  # fmt: skip
    out = invoke("learn", d / "small.yaml", "-n", 2000, "--seed", 2, "--weight-field", "2,2", "--out", tmp_path / "run",
                 "-q", "--no-plots")  # fmt: skip
    assert out.exit_code == 0, out.output
    learned = json.loads((tmp_path / "run/weights.json").read_text())["field"]
    assert res.weights == np.reshape(learned["final"], (4, 3)).tolist()
    res = tn.tune(worlds[:1], field, tn.Spec("random", 400, 0, n=50, holdout=100), tmp_path / "b", prepared=ws,
                  plots=False)  # fmt: skip
    rows = _trace(tmp_path / "b")
    assert list(rows[0])[4:] == names and res.simulated == res.used == 400
    assert len({float(rows[0][k]) for k in names}) == 12  # every cell's weights drawn on their own
