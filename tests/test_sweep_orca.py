"""``planner: orca`` in a sweep spec: every point ``pathplan evaluate WORLD --planner orca`` into a run directory."""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import pytest
from runs_helpers import invoke, refused, snapshot

from pathplan_cli.config import load_sweep
from pathplan_cli.runs.executors import InProcess
from pathplan_cli.runs.sweep import run_sweep

SPEC = "name: orca\nplanner: orca\nworlds: [team_swap, team_crossing]\nexperiment: team\nepisodes: 6\nwindow: 6\n"
SPEC += "grid: {learning.seed: [0, 1]}\n"


def spec(tmp_path: Path, text: str = SPEC) -> Path:
    p = tmp_path / "spec.yaml"
    p.write_text(text)
    return p


def rows(out: Path) -> list[dict[str, str]]:
    with open(out / "summary.csv", newline="") as f:
        return list(csv.DictReader(f))


def test_an_unknown_planner_is_exit_2_naming_the_spec_and_the_key(tmp_path):
    p = spec(tmp_path, SPEC.replace("planner: orca", "planner: rvo"))
    before = snapshot(tmp_path)
    refused(invoke("sweep", p, "--out", tmp_path / "out", "--quiet"), str(p), "`planner`", "'paper' or 'orca'")
    assert snapshot(tmp_path) == before and not (tmp_path / "out").exists()


def test_an_orca_spec_without_pyrvo_is_exit_2_naming_the_extra_and_makes_nothing(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "pyrvo", None)  # import pyrvo raises ImportError
    p = spec(tmp_path)
    before = snapshot(tmp_path)
    refused(invoke("sweep", p, "--out", tmp_path / "out", "--quiet"), str(p), "planner: orca", "pathplan[baselines]")
    assert snapshot(tmp_path) == before and not (tmp_path / "out").exists()


def test_without_episodes_an_orca_point_runs_window_episodes_seeded_by_its_seed(tmp_path):
    sw = load_sweep(spec(tmp_path, SPEC.replace("episodes: 6\n", "")))
    assert [(p.experiment.learning.episodes, p.experiment.learning.seed) for p in sw.points] == [(6, 0), (6, 1)] * 2


def test_an_orca_sweep_on_a_process_pool_gives_the_rows_of_evaluate_planner_orca_of_each_seed(tmp_path):
    pytest.importorskip("pyrvo")
    out = tmp_path / "out"
    res = invoke("sweep", spec(tmp_path), "--out", out, "--executor", "pool", "--workers", 2, "--quiet", "--no-plots")
    assert res.exit_code == 0, res.output
    got = rows(out)
    assert [(r["world"], r["learning.seed"], r["status"]) for r in got] == [
        (w, s, "done") for w in ("team_swap", "team_crossing") for s in ("0", "1")
    ]
    for r in got:
        ev = json.loads(invoke("evaluate", r["world"], "-e", "team", "--planner", "orca", "-n", 6, "--seed",
                               r["learning.seed"], "--json").output)["stochastic"]  # fmt: skip
        run = Path(r["run_dir"])
        for name in ("before.json", "after.json"):  # ORCA learns nothing: before and after are one evaluation
            assert json.loads((run / name).read_text())["team"] == ev
        for col, key in [("success", "success_rate"), ("robot_robot", "robot_robot_collision_rate"),
                         ("robot_obstacle", "robot_obstacle_collision_rate"), ("all_arrived", "all_arrived_rate"),
                         ("makespan", "makespan"), ("min_distance", "min_inter_robot_distance"), ("R", "R")]:  # fmt: skip
            assert float(r[f"{col}_before"]) == pytest.approx(ev[key], rel=1e-5)
            assert float(r[f"{col}_after"]) == pytest.approx(ev[key], rel=1e-5)
        assert r["episodes"] == "6" and float(r["R_last"]) == pytest.approx(ev["R"], rel=1e-5)  # the log's 6
        assert r["b1"] == r["b_rep"] == r["gain"] == ""  # no weights, no learning
        assert len(list(run.glob("log-*.mcap"))) == 1
    replay = invoke("replay", got[0]["run_dir"], "--episode", 5)
    assert replay.exit_code == 0, replay.output
    md = (out / "summary.md").read_text()  # said as ORCA's, not as a learned run's
    assert "ORCA evaluations (planner: orca), no learning" in md and "initial weights" not in md


def test_a_half_done_orca_sweep_is_finished_by_running_it_again(tmp_path):
    pytest.importorskip("pyrvo")
    sw = load_sweep(spec(tmp_path))
    out = tmp_path / "out"
    first, second = out / sw.points[0].name, out / sw.points[1].name

    def stop() -> bool:  # the first point done, the second stopped once it has logged its episodes
        return (first / "orca.json").exists() and any(second.glob("log-*.mcap"))

    res = run_sweep(sw, out, InProcess(), should_stop=stop, plots=False)
    assert [r.status for r in res.runs] == ["done", "interrupted", "interrupted", "interrupted"]
    assert any(second.glob("log-*.mcap")) and not (second / "orca.json").exists()  # half done
    assert not (out / sw.points[2].name).exists()  # never begun
    kept = snapshot(first)
    res = run_sweep(sw, out, InProcess(), plots=False)
    assert [r.status for r in res.runs] == ["done"] * 4
    assert snapshot(first) == kept  # finished: skipped, not run again
    again = tmp_path / "again"
    run_sweep(sw, again, InProcess(), plots=False)
    skip = {"wall_seconds", "run_dir"}
    resumed, whole = rows(out), rows(again)
    assert [{k: v for k, v in r.items() if k not in skip} for r in resumed] == [
        {k: v for k, v in r.items() if k not in skip} for r in whole
    ]
    assert len(list(second.glob("log-*.mcap"))) == 1  # the half-done log replaced, not appended to


def test_an_orca_sweep_refuses_an_out_that_holds_learned_runs(tmp_path):
    pytest.importorskip("pyrvo")
    learned = spec(tmp_path, SPEC.replace("planner: orca\n", "").replace("episodes: 6", "episodes: 20"))
    out = tmp_path / "out"
    run_sweep(load_sweep(learned), out, InProcess(), plots=False)
    before = snapshot(out)
    refused(invoke("sweep", spec(tmp_path), "--out", out, "--quiet"), "holds a learned run", "planner: orca")
    assert snapshot(out) == before


def test_report_team_reads_an_orca_sweep_beside_a_learned_one(tmp_path):
    pytest.importorskip("pyrvo")
    orca = tmp_path / "orca"
    run_sweep(load_sweep(spec(tmp_path, SPEC.replace("[team_swap, team_crossing]", "[team_swap]"))), orca, InProcess())
    learned = tmp_path / "learned"
    text = SPEC.replace("planner: orca\n", "").replace("[team_swap, team_crossing]", "[team_swap]")
    run_sweep(load_sweep(spec(tmp_path, text.replace("episodes: 6", "episodes: 50"))), learned, InProcess())
    res = invoke("report", "team", learned, orca, "--eval", 5, "--window", 10, "--json", tmp_path / "t.json")
    assert res.exit_code == 0, res.output
    recs = json.loads((tmp_path / "t.json").read_text())
    assert [(r["case"], r["seed"]) for r in recs] == [(recs[0]["case"], 0), (recs[0]["case"], 1)] + [
        ("ORCA (no learning)", 0),
        ("ORCA (no learning)", 1),
    ]
    for r in recs[2:]:  # evaluation seed 1000 + seed, as for a learned run, the same for before and after
        ev = invoke(
            "evaluate", "team_swap", "-e", "team", "--planner", "orca", "-n", 5, "--seed", 1000 + r["seed"], "--json"
        )
        ev = json.loads(ev.output)
        assert r["before"] == r["after"] == ev["stochastic"] and r["b_learned"] == []
        assert r["deterministic_after"] == ev["deterministic"]
    assert "**team_swap**, ORCA (no learning)" in res.output and "ORCA episodes logged" in res.output
    alone = invoke("report", "team", orca, "--eval", 2, "--window", 10)
    assert alone.exit_code == 0 and alone.stdout.startswith("ORCA, seeds 0, 1;"), alone.output  # no learning episodes
    outcomes = invoke("report", "team-outcomes", tmp_path / "t.json", "--eval", 5)
    assert outcomes.exit_code == 0, outcomes.output
    assert "| team_swap | 0 | ORCA | 1.00," in outcomes.output


def test_the_shipped_orca_specs_make_the_points_the_docs_name():
    root = Path(__file__).parent.parent
    sw = load_sweep(root / "experiments/sweeps/team-orca.yaml")
    assert sw.spec.planner == "orca" and len(sw.points) == 9
    assert {(p.world.name, p.experiment.learning.seed) for p in sw.points} == {
        (w, s) for w in ("team_swap", "team_crossing", "team_circle") for s in (0, 1, 2)
    }
    suite = load_sweep(root / "experiments/sweeps/team-suite-orca.yaml")
    files = sorted((root / "worlds/team-suite").glob("*.yaml"))
    assert len(files) >= 30 and {Path(p.world_file).name for p in suite.points} == {f.name for f in files}
    assert len(suite.points) == len(files) and suite.spec.planner == "orca"
