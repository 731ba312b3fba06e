"""`pathplan report team-study`: every configuration x world in one table, from learned sweeps, tunes and ORCA.

The table's numbers are checked by hand on made-up rows (mean ± sd over seeds, the goal's thresholds, a
suite's families); end to end, the untuned planner scored through a learned run and through a tune's
``fixed`` weights must be the same numbers (two routes to one evaluation), and a learned row must equal
``team_summary`` of the run's weights computed here."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pathplan_cli import config
from pathplan_cli.analysis import team_study as ts
from pathplan_cli.config import load_sweep
from pathplan_cli.errors import PathplanError
from pathplan_cli.runs.executors import InProcess
from pathplan_cli.runs.sweep import run_sweep
from tests.runs_helpers import invoke, refused

ROOT = Path(__file__).resolve().parents[1]


def m(success: float, rr: float, makespan: float | None = 30.0) -> dict:
    return {
        "success_rate": success,
        "robot_robot_collision_rate": rr,
        "robot_obstacle_collision_rate": 0.0,
        "makespan": makespan,
        "min_inter_robot_distance": 3.0,
    }


def row(world: str, config: str, seed: int, metrics: dict, episodes: int = 100) -> dict:
    return {"world": world, "config": config, "seed": seed, "episodes": episodes, "metrics": metrics}


def test_the_table_is_the_mean_and_sd_over_seeds_and_the_goal_holds_on_every_seed():
    rows = [
        row("w", "a", 0, m(0.96, 0.01)),  # exactly 1 %: within the goal
        row("w", "a", 1, m(1.00, 0.00)),
        row("w", "b", 0, m(0.99, 0.0)),
        row("w", "b", 1, m(0.94, 0.0)),  # one seed below 95 %: not met
        row("w", "a", 1, m(0.0, 1.0)),  # a second row of (w, a, 1): the first is kept
        row("w", "c", 0, m(0.0, 0.5, None)),  # never arrived: no makespan
    ]
    text = ts.table(rows)
    # a: success (0.96, 1.00) -> 98.0 % ± 2.8 % (sd with ddof 1: 0.04 / sqrt 2); contacts 0.5 % ± 0.7 %
    assert (
        "| a | 0, 1 | 100 | 98.0 % ± 2.8 % | 0.5 % ± 0.7 % | 0.0 % ± 0.0 % | 30.00 ± 0.00 | 3.00 ± 0.00 | yes |" in text
    )
    assert "| b | 0, 1 | 100 | 96.5 % ± 3.5 % | 0.0 % ± 0.0 % |" in text and text.split("| b |")[1].split("\n")[
        0
    ].endswith("| no |")
    assert "| c | 0 | 100 | 0.0 % | 50.0 % | 0.0 % | - | 3.00 | no |" in text


def test_a_suite_is_reported_by_family_each_world_one_entry(tmp_path):
    index = tmp_path / "suite" / "index.csv"
    index.parent.mkdir()
    index.write_text("file,index,family\nw0.yaml,0,swap\nw1.yaml,1,swap\nw2.yaml,2,circle\n")
    rows = [
        row("w0", "orca", 0, m(1.0, 0.0)),
        row("w0", "orca", 1, m(0.8, 0.2)),  # w0's mean: 0.9, 0.1
        row("w1", "orca", 0, m(0.5, 0.0)),
        row("w2", "orca", 0, m(0.97, 0.005)),
    ]
    fam = ts.by_family(rows, index)
    swap = next(r for r in fam if r["world"] == "swap (suite)")
    assert swap["metrics"]["success_rate"] == pytest.approx(0.9) and swap["metrics"][
        "robot_robot_collision_rate"
    ] == pytest.approx(0.1)
    text = ts.table(fam, "worlds")
    # swap: worlds w0 (0.9) and w1 (0.5): 70.0 % ± 28.3 %; neither meets the goal
    assert "| orca | 0, 1 | 100 | 70.0 % ± 28.3 % |" in text and "| 0 of 2 |" in text
    assert "| 1 of 1 |" in text  # the circle's one world meets it
    with pytest.raises(PathplanError, match="no row for the world"):
        ts.by_family([row("elsewhere", "orca", 0, m(1, 0))], index)


def test_each_experiment_is_labelled_by_its_variants():
    exp = {
        n: config.load_experiment(ROOT / "experiments" / f"{n}.yaml")
        for n in ("team", "team_clip", "team_goal", "team_predict")
    }
    assert ts.label(exp["team"]) == "the paper's rule"
    assert ts.label(exp["team_clip"]) == "clipped"
    assert ts.label(exp["team_goal"]) == "team-goal reward, clipped"
    assert ts.label(exp["team_predict"]) == "predictive repulsion, clipped"


def test_learned_runs_and_tunes_in_one_table_the_untuned_planner_the_same_by_both_routes(tmp_path):
    from pathplan_cli.analysis.team_report import EVAL_SEED
    from pathplan_cli.core.team import TeamScene
    from pathplan_cli.learn.runner import runner_for
    from pathplan_cli.learn.team_metrics import team_summary

    spec = tmp_path / "s.yaml"
    spec.write_text("worlds: [team_swap]\nexperiment: team\nepisodes: 300\ngrid: {learning.seed: [0, 1]}\n")
    out = tmp_path / "sweep"
    assert all(r.status == "done" for r in run_sweep(load_sweep(spec), out, InProcess(), plots=False).runs)
    tunes = tmp_path / "tunes"
    for seed in (0, 1):
        res = invoke("tune", "team_swap", "-e", "team", "--method", "fixed", "--budget", 0, "--seed", seed, "--holdout", 50,
                     "--out", tunes / f"fixed-s{seed}", "--no-plots", "-q")  # fmt: skip
        assert res.exit_code == 0, res.output
    js, png = tmp_path / "rows.json", tmp_path / "study.png"
    res = invoke("report", "team-study", out, "--tunes", tunes, "--eval", 40, "--json", js, "--figure", png)
    assert res.exit_code == 0, res.output
    rows = json.loads(js.read_text())
    untuned = [r for r in rows if r["config"] == "untuned: the paper's terms"]
    assert len(untuned) == 4  # two seeds, by the learned runs and by the tunes
    for seed in (0, 1):
        a, b = (r["metrics"] for r in untuned if r["seed"] == seed)
        assert a == b
    learned = next(r for r in rows if r["config"] == "learned: the paper's rule" and r["seed"] == 1)
    run = out / "team_swap" / "seed=1"
    world, exp = config.load_world(run / "world.yaml"), config.load_experiment(run / "experiment.yaml")
    team = TeamScene.build(world, exp)
    b = np.asarray(json.loads((run / "weights.json").read_text())["final"], float)
    want = team_summary(team, exp, b, 40, EVAL_SEED + 1, runner_for(team, exp)[0])
    assert learned["metrics"]["success_rate"] == want["success_rate"]
    assert learned["metrics"]["robot_robot_collision_rate"] == want["robot_robot_collision_rate"]
    assert "| learned: the paper's rule | 0, 1 | 300 |" in res.output and png.stat().st_size > 10_000
    again = invoke("report", "team-study", out, "--eval", 40, "--json", js)
    refused(again, "--json", "--force")  # an existing output is not overwritten


def test_inputs_that_are_not_a_study_are_refused(tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    refused(invoke("report", "team-study", empty), "summary.csv")  # not a sweep
    (tmp_path / "sweep").mkdir()
    (tmp_path / "sweep" / "summary.csv").write_text("name,run_dir\n")
    refused(invoke("report", "team-study", tmp_path / "sweep", "--tunes", empty), "--tunes", "no finished tune")
    refused(invoke("report", "team-study", tmp_path / "sweep", "--index", tmp_path / "no.csv"), "--index")


def test_the_study_specs_make_the_runs_and_tunes_the_docs_report(tmp_path):
    from pathplan_cli.config.sweep import load_tune_study
    from pathplan_cli.runs.tune_study import tune_dirs

    specs = ROOT / "experiments" / "sweeps"
    worlds = {"team_swap", "team_crossing", "team_circle"}
    base = load_sweep(specs / "team-study.yaml").points
    assert len(base) == 18 and {p.world.name for p in base} == worlds
    assert {(p.experiment.learning.clip_weights, p.experiment.learning.episodes) for p in base} == {
        (False, 100_000),
        (True, 100_000),
    }
    variants = load_sweep(specs / "team-study-variants.yaml").points
    got = {(p.experiment.reward.team, p.experiment.objective.interaction.repulsion.predict) for p in variants}
    assert len(variants) == 27 and got == {("goal", False), ("mean", True), ("goal", True)}
    assert all(p.experiment.learning.clip_weights for p in variants)
    boxes = {}
    for name, methods in [
        ("team-tuning", 2),
        ("team-tuning-predict", 2),
        ("team-tuning-goal", 2),
        ("team-tuning-goal-predict", 1),
    ]:
        tunes = tune_dirs(load_tune_study(specs / f"{name}.yaml"), tmp_path)
        assert len(tunes) == 3 * 3 * (1 + methods), name  # worlds x seeds x (fixed + methods)
        boxes[name] = {t[2].box for t in tunes if t[2].method != "fixed"}
    assert boxes["team-tuning-goal"] == boxes["team-tuning-goal-predict"] == {(0.01, 100.0)}
    suite = load_tune_study(specs / "team-suite-tuning.yaml")
    assert len(suite.groups) == len(list((ROOT / "worlds/team-suite").glob("*.yaml")))


def test_a_tune_study_case_passes_its_box_to_every_tune(tmp_path):
    from pathplan_cli.config.sweep import load_tune_study
    from pathplan_cli.runs.tune_study import check_study, tune_dirs

    spec = tmp_path / "t.yaml"
    spec.write_text("experiment: team\nmethods: [cma]\nseeds: [0]\ncases:\n"
                    "  - {name: s, worlds: [team_swap], budgets: [1000], box: [0.1, 1000]}\n")  # fmt: skip
    study = load_tune_study(spec)
    assert {t[2].box for t in tune_dirs(study, tmp_path)} == {(0.1, 1000.0)}
    spec.write_text(spec.read_text().replace("[0.1, 1000]", "[10, 1]"))
    with pytest.raises(PathplanError, match=r"t\.yaml: the tune s/.*--box 10,1: empty or inverted"):
        check_study(load_tune_study(spec), tmp_path)


def test_a_tune_study_without_doc_prints_its_tables_and_writes_only_into_its_out(tmp_path, monkeypatch):
    spec = tmp_path / "t.yaml"
    spec.write_text("experiment: team\nmethods: [cma]\nseeds: [0]\ncases:\n"
                    "  - {name: s, worlds: [team_swap], budgets: [400], holdout: 20, n: 20}\n")  # fmt: skip
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)  # a docs/ here would be the default --docs of a --doc run
    res = invoke("report", "tuning", spec, "--out", tmp_path / "t")
    assert res.exit_code == 0, res.output
    assert "| s | 400 | cma |" in res.output and list(work.iterdir()) == []
    assert (tmp_path / "t" / "tuning-s-400.png").is_file()
    again = invoke("report", "tuning", spec, "--out", tmp_path / "t")  # finished tunes are kept, the tables again
    assert again.exit_code == 0 and "| s | 400 | cma |" in again.output
