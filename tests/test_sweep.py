"""Sweeps that run: resume, a failing run, Ctrl-C, the summary (every executor: test_executors.py)."""

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from test_sweep_spec import write_spec
from typer.testing import CliRunner

from pathplan_cli.cli.app import app
from pathplan_cli.config import load_sweep
from pathplan_cli.runs import training
from pathplan_cli.runs.executors import InProcess
from pathplan_cli.runs.sweep import run_sweep

runner = CliRunner()

SPEC = """
name: t
worlds: ["worlds/*.yaml"]
episodes: 3000
window: 500
grid:
  learning.seed: [0, 1]
"""


def weights(out: Path) -> dict[str, list[float]]:
    return {
        str(f.parent.relative_to(out)): json.loads(f.read_text())["final"] for f in sorted(out.glob("*/*/weights.json"))
    }


@pytest.fixture
def spec(tmp_path) -> Path:
    return write_spec(tmp_path, SPEC)


@pytest.fixture
def reference(spec, tmp_path) -> dict[str, list[float]]:
    """Every point learned by a plain `training.create_run` + `train`, one after the other."""
    out = tmp_path / "plain"
    for p in load_sweep(spec).points:
        training.train(training.create_run(p.world, p.experiment, out / p.name))
    return weights(out)


def test_an_interrupted_sweep_resumes_and_a_finished_run_is_skipped(spec, tmp_path, reference):
    sw = load_sweep(spec)
    out = tmp_path / "out"
    calls = []

    def stop_in_the_second_run() -> bool:
        return bool(calls) and calls[-1].episodes >= 5000  # the first run ends, the second stops after 2 chunks

    res = run_sweep(sw, out, InProcess(), on_progress=calls.append, should_stop=stop_in_the_second_run, plots=False)
    assert [r.status for r in res.runs] == ["done", "interrupted", "interrupted", "interrupted"]
    assert res.interrupted
    second = json.loads((out / sw.points[1].name / "checkpoint.json").read_text())["episode"]
    assert 0 < second < 3000
    first_log = out / sw.points[0].name / "log-0000.mcap"
    stamp = first_log.stat().st_mtime_ns
    rows = list(csv.DictReader(open(out / "summary.csv")))
    assert [r["status"] for r in rows] == ["done", "interrupted", "interrupted", "interrupted"]

    res = run_sweep(sw, out, InProcess(), plots=False)
    assert [r.status for r in res.runs] == ["done"] * 4
    assert first_log.stat().st_mtime_ns == stamp  # the finished run was not touched
    assert weights(out) == reference  # the resumed runs end where uninterrupted ones do


def test_a_run_killed_between_training_and_scoring_is_scored_on_the_rerun(spec, tmp_path):
    """A finished run without ``before.json`` (killed after training, before scoring) is not done."""
    sw = load_sweep(spec)
    out = tmp_path / "out"
    assert [r.status for r in run_sweep(sw, out, InProcess(), plots=False).runs] == ["done"] * 4
    before = out / sw.points[0].name / "before.json"
    scored = before.read_text()
    before.unlink()
    res = run_sweep(sw, out, InProcess(), plots=False)
    assert [r.status for r in res.runs] == ["done"] * 4
    assert before.read_text() == scored  # scored again, with the run's seed: the same numbers


def test_a_failing_run_is_reported_and_the_others_finish(spec, tmp_path):
    sw = load_sweep(spec)
    out = tmp_path / "out"
    p = sw.points[2]
    training.create_run(p.world, p.experiment, out / p.name)
    (out / p.name / "checkpoint.json").write_text("{broken")  # as a full disk might leave it
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(out), "--workers", "2", "-q"])
    assert res.exit_code == 2, res.output
    assert "1 of 4 runs failed" in res.output
    rows = list(csv.DictReader(open(out / "summary.csv")))
    assert [r["status"] for r in rows] == ["done", "done", "failed", "done"]
    assert "checkpoint.json: not valid JSON" in rows[2]["error"]
    assert "checkpoint.json: not valid JSON" in (out / "summary.md").read_text()
    for r in rows:
        if r["status"] == "done":
            assert r["episodes"] == "3000" and float(r["R_last"]) > 0 and r["R_before"] and r["b3"]


def test_summary_figures_and_run_directories_work_with_the_other_commands(spec, tmp_path):
    out = tmp_path / "out"
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(out), "--workers", "1", "-q"])
    assert res.exit_code == 0, res.output
    for f in ("summary.csv", "summary.md", "sweep.yaml", "fig_curves.png", "fig_final_R.png", "fig_worlds.png"):
        assert (out / f).is_file(), f
    header = next(csv.reader(open(out / "summary.csv")))
    for col in ("name", "world", "learning.seed", "b1", "b2", "b3", "R_last", "R_time_last", "R_dist_last"):
        assert col in header
    for col in ("collision_rate", "arrival_rate", "wall_seconds", "status", "error", "R_before", "gain"):
        assert col in header
    run = out / "a" / "seed=1"
    assert runner.invoke(app, ["evaluate", "--from", str(run), "-n", "200", "--json"]).exit_code == 0
    assert runner.invoke(app, ["replay", str(run), "--json"]).exit_code == 0
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(out), "--workers", "1", "-q"])  # all finished: a no-op
    assert res.exit_code == 0, res.output


def test_ctrl_c_stops_every_worker_keeps_everything_and_exits_130(tmp_path):
    spec = write_spec(tmp_path, SPEC.replace("episodes: 3000", "episodes: 2000000"))
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "pathplan_cli", "sweep", str(spec), "--out", str(out), "--workers", "2", "-q"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.time() + 180
    while len(list(out.glob("*/*/log-0000.mcap"))) < 2 and time.time() < deadline:
        time.sleep(0.05)
    time.sleep(1.0)  # both workers are learning now

    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C reaches the whole process group, workers too
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr.decode()
    rows = list(csv.DictReader(open(out / "summary.csv")))
    assert [r["status"] for r in rows] == ["interrupted"] * 4
    started = [r for r in rows if r["episodes"]]
    assert len(started) == 2  # the two that ran; the others were never started ...
    assert all(not Path(r["run_dir"]).exists() for r in rows if r not in started)  # ... nor made
    for r in started:
        assert 0 < int(r["episodes"]) < 2_000_000
        ckpt = json.loads((Path(r["run_dir"]) / "checkpoint.json").read_text())["episode"]
        assert ckpt == int(r["episodes"])


TEAM_COLUMNS = {
    "R": "R", "success": "success_rate", "robot_robot": "robot_robot_collision_rate",
    "robot_obstacle": "robot_obstacle_collision_rate", "all_arrived": "all_arrived_rate", "makespan": "makespan",
    "min_distance": "min_inter_robot_distance",
}  # fmt: skip
"""summary.csv's team columns (<name>_before, <name>_after) -> the key `evaluate --json` gives the metric."""
TEAM_SPEC = """
name: team
worlds: [team_swap]
experiment: team
episodes: 400
window: 100
grid:
  learning.seed: [0, 1]
  objective.weight_field: [null, {kind: robot}]
"""


def test_a_team_sweep_scores_every_run_as_evaluate_does(tmp_path):
    """team_swap (2 robots, the repulsion term), shared and per-robot weights, 2 seeds: every run is a
    learn run, and the summary's team metrics before and after learning are `evaluate --from RUN`'s."""
    spec = write_spec(tmp_path, TEAM_SPEC)
    out = tmp_path / "out"
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(out), "--workers", "1", "-q"])
    assert res.exit_code == 0, res.output
    rows = list(csv.DictReader(open(out / "summary.csv")))
    assert [r["status"] for r in rows] == ["done"] * 4
    for row in rows:
        run = Path(row["run_dir"])
        ev = runner.invoke(app, ["evaluate", "--from", str(run), "-n", "100", "--json"])
        assert ev.exit_code == 0, ev.output
        doc = json.loads(ev.output)
        assert doc["seed"] == int(row["learning.seed"])
        for when, column in (("before", "initial"), ("after", "learned")):
            scored = json.loads((run / f"{when}.json").read_text())
            assert scored["team"] == doc[column]["stochastic"]  # exactly
            assert scored["weights"] == doc[column]["weights"]
            for short, key in TEAM_COLUMNS.items():
                v, cell = doc[column]["stochastic"][key], row[f"{short}_{when}"]
                assert cell == "" if v is None else float(cell) == float(f"{v:.6g}"), (short, when, cell, v)
        final = json.loads((run / "weights.json").read_text())["final"]  # per-robot weights: robot 0's row
        assert [float(row[k]) for k in ("b1", "b2", "b3", "b_rep")] == [float(f"{b:.6g}") for b in final]
        learned = np.array(doc["learned"]["weights"])
        assert learned.shape == ((2, 4) if "robot" in row["objective.weight_field"] else (4,))
        assert not np.allclose(learned, 1.0)  # it learned
        assert float(row["gain"]) == pytest.approx(float(row["R_last"]) - float(row["R_before"]), abs=1e-5)
    md = (out / "summary.md").read_text()
    assert "## Teams" in md and md.count("| team_swap |") == 4  # two settings, in both tables


def test_a_run_whose_worker_died_inside_create_run_is_made_again_and_other_inputs_are_kept(spec, tmp_path, reference):
    """A worker killed between a run's inputs and its first checkpoint left world.yaml and
    experiment.yaml only: the rerun makes the run again (the same bytes) instead of failing
    with "no checkpoint.json"; a directory holding other inputs is still refused."""
    from pathplan_cli.runs import rundir

    sw = load_sweep(spec)
    out = tmp_path / "out"
    cut = out / sw.points[1].name
    cut.mkdir(parents=True)
    rundir.save_inputs(cut, sw.points[1].world, sw.points[1].experiment)  # as create_run does first
    res = run_sweep(sw, out, InProcess(), plots=False)
    assert [r.status for r in res.runs] == ["done"] * 4, [r.error for r in res.runs]
    assert weights(out) == reference

    other = tmp_path / "other"
    other.mkdir()
    rundir.save_inputs(other, sw.points[0].world, sw.points[0].experiment)
    with pytest.raises(Exception, match="no checkpoint.json"):
        training.create_run(sw.points[1].world, sw.points[1].experiment, other)  # not its inputs: refused
    assert not (other / "checkpoint.json").exists()
