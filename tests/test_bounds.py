"""Sizes a user controls stay bounded, and the errors they meet name their input (issue 23)."""

from __future__ import annotations

import itertools
import tracemalloc

import numpy as np
import pytest
from runs_helpers import SMALL, invoke, refused
from test_sweep_spec import write_spec

from pathplan_cli.config import limits, load_experiment, load_sweep, load_world
from pathplan_cli.core.objective import Scene
from pathplan_cli.errors import PathplanError
from pathplan_cli.learn import evaluate as ev
from pathplan_cli.learn.runner import runner_for
from pathplan_cli.runs import estimate
from pathplan_cli.runs.executors import InProcess
from pathplan_cli.runs.sweep import run_sweep


def _spec(tmp_path, grid: str, episodes: int = 2000):
    return write_spec(tmp_path, f"name: t\nworlds: ['worlds/*.yaml']\nepisodes: {episodes}\ngrid:\n{grid}")


def test_a_grid_of_a_billion_combinations_is_refused_before_it_is_built(tmp_path, monkeypatch):
    values = list(range(1, 1001))
    grid = "".join(f"  {k}: {values}\n" for k in ("learning.seed", "policy.temperature", "reward.c1"))
    spec = _spec(tmp_path, grid)

    def never(*a):
        raise AssertionError("the combinations were built")

    monkeypatch.setattr(itertools, "product", never)
    with pytest.raises(PathplanError, match=r"2,000,000,000 runs, more than the limit of 10,000"):
        load_sweep(spec)
    out = tmp_path / "out"
    refused(invoke("sweep", spec, "--out", out, "-q"), str(spec), "limit of 10,000 runs")
    assert not out.exists()


def test_the_runs_of_a_sweep_are_bounded(tmp_path):
    n = limits.MAX_SWEEP_RUNS // 2 + 1  # two worlds
    spec = _spec(tmp_path, f"  learning.seed: {list(range(n))}\n")
    with pytest.raises(PathplanError, match=f"2 world\\(s\\) x {n:,} combinations"):
        load_sweep(spec)


def test_the_sweep_error_names_the_run(tmp_path):
    spec = _spec(tmp_path, "  learning.seed: [0, -1]\n")
    with pytest.raises(PathplanError, match="the run a/seed=-1"):
        load_sweep(spec)


def test_a_sweep_too_long_for_a_day_is_refused_before_anything_is_made(tmp_path, monkeypatch):
    monkeypatch.setattr(estimate.shutil, "disk_usage", lambda p: type("U", (), {"free": 10**18})())  # time alone
    spec = _spec(tmp_path, "  learning.seed: [0, 1]\n", episodes=limits.MAX_EPISODES)
    out = tmp_path / "out"
    with pytest.raises(PathplanError, match=r"the sweep \(4 runs\) would take about .* hours.*--force"):
        run_sweep(load_sweep(spec), out, InProcess(), should_stop=lambda: True, plots=False)
    assert not out.exists()


def test_a_sweep_whose_logs_do_not_fit_the_disk_is_refused(tmp_path, monkeypatch):
    spec = _spec(tmp_path, "  learning.seed: [0, 1]\n")
    free = 1000  # bytes: far less than four runs' logs
    monkeypatch.setattr(estimate.shutil, "disk_usage", lambda p: type("U", (), {"free": free})())
    out = tmp_path / "out"
    res = invoke("sweep", spec, "--out", out, "-q", "--workers", "1")
    refused(res, "the sweep (4 runs) needs about", "of log", "--force")
    assert not out.exists()


def test_a_run_directory_is_made_when_its_run_starts(tmp_path):
    spec = _spec(tmp_path, "  learning.seed: [0, 1]\n")
    sw = load_sweep(spec)
    out = tmp_path / "out"
    res = run_sweep(sw, out, InProcess(), should_stop=lambda: (out / sw.points[0].name / "before.json").exists())
    assert [r.status for r in res.runs] == ["done", "interrupted", "interrupted", "interrupted"]
    assert [(out / p.name).exists() for p in sw.points] == [True, False, False, False]
    assert invoke("sweep", spec, "--out", out, "-q", "--workers", "1").exit_code == 0  # and the rest later
    assert all((out / p.name / "before.json").is_file() for p in sw.points)


def test_evaluate_episodes_are_bounded(tmp_path, monkeypatch):
    def never(*a, **k):
        raise AssertionError("episodes ran")

    monkeypatch.setattr(ev, "run", never)
    res = invoke("evaluate", "fig1", "-n", limits.MAX_EVALUATE_EPISODES + 1)
    refused(res, "--episodes", f"{limits.MAX_EVALUATE_EPISODES}")


def _small_scene(tmp_path):
    (tmp_path / "small.yaml").write_text(SMALL)
    w, e = load_world(tmp_path / "small.yaml"), load_experiment("paper")
    scene = Scene.build(w, e)
    return scene, e, runner_for(scene, e)[0]


def test_evaluate_statistics_are_those_of_every_episode(tmp_path):
    scene, e, runner = _small_scene(tmp_path)
    b = np.array([1.0, 0.5, 0.2])
    rows = ev.episodes_at(scene, e, b, 3000, 7, runner)
    assert 0 < rows["arrived"].mean() < 1 and 0 < rows["collided"].mean() < 1  # every statistic has work to do
    got = ev.stochastic(scene, e, b, 3000, 7, runner)
    for k in ("R", "R_time", "R_dist", "min_clearance"):
        assert got[k]["mean"] == pytest.approx(rows[k].mean(), rel=1e-12)
        assert got[k]["sd"] == pytest.approx(rows[k].std(ddof=1), rel=1e-9)
    assert got["collision_rate"] == pytest.approx(rows["collided"].mean())
    assert got["mean_arrival_time"] == pytest.approx(rows["steps"][rows["arrived"]].mean())


def test_evaluate_memory_does_not_grow_with_the_episodes(tmp_path):
    scene, e, runner = _small_scene(tmp_path)
    b = np.ones(3)
    ev.stochastic(scene, e, b, 1000, 0, runner)  # compiled and cached before measuring

    def peak(n: int) -> int:
        tracemalloc.start()
        ev.stochastic(scene, e, b, n, 0, runner)
        top = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        return top

    small, large = peak(2_000), peak(100_000)  # the rows of 100,000 episodes alone are ~9 MB
    assert large < small + 2_000_000, (small, large)


def test_worlds_generate_prints_progress_lines_off_a_terminal(tmp_path):
    res = invoke("worlds", "generate", "--n", "2", "--seed", "0", "--out", tmp_path / "g")
    assert res.exit_code == 0, res.output
    assert "generated 1/2 worlds" in res.output and "generated 2/2 worlds" in res.output


def test_worlds_generate_refuses_a_negative_seed_and_makes_nothing(tmp_path):
    out = tmp_path / "g"
    refused(invoke("worlds", "generate", "--n", "2", "--seed", "-1", "--out", out), "--seed", "-1")
    assert not out.exists()


def test_an_unknown_world_suggests_the_closest_bundled_one():
    refused(invoke("plan", "fig"), "bundled:", "did you mean `fig1`?")


def test_a_robot_weight_field_on_one_robot_names_both_files(tmp_path):
    exp = tmp_path / "robots.yaml"
    exp.write_text("objective:\n  weight_field: {kind: robot}\n")
    for cmd in (["plan", "fig1"], ["learn", "fig1", "--out", tmp_path / "run"], ["evaluate", "fig1", "-n", "10"]):
        refused(invoke(*cmd, "-e", exp), str(exp), "fig1.yaml", "kind `robot`", "one robot")
    assert not (tmp_path / "run").exists()
