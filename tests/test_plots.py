"""Figures and replay from the log alone: PNG sizes, summary numbers, sparkline, CSV, GIF."""

from __future__ import annotations

import csv
import shutil

import numpy as np
import pytest
from PIL import Image
from test_log import experiment, small_world, synthetic_batch, write_synthetic

from pathplan_cli.analysis.plots import DPI, FIGSIZE, plot_episode, plot_rewards, plot_run
from pathplan_cli.analysis.replay import episode_gif, export_csv, sparkline, summary
from pathplan_cli.core.objective import Scene
from pathplan_cli.core.team import rollout
from pathplan_cli.errors import PathplanError
from pathplan_cli.learn import reinforce as learn
from pathplan_cli.runlog import RunLog, log_files, read_log

PIXELS = (int(FIGSIZE[0] * DPI), int(FIGSIZE[1] * DPI))


def learned_run(run_dir, seed=0, episodes=20):
    world, exp = small_world(), experiment(seed=seed, episodes=episodes)
    scene = Scene.build(world, exp)
    with RunLog(run_dir, world, exp, path_every=5) as log:
        learn.run(scene, exp, learn.LearnerState.start(exp), episodes, chunk=10, on_chunk=log.on_chunk)
    return run_dir


def _png_ok(path):
    assert path.exists() and path.stat().st_size > 5000
    with Image.open(path) as im:
        assert im.size == PIXELS
        px = np.asarray(im.convert("L"))
    assert px.std() > 5  # not a blank canvas


def test_plot_run_needs_nothing_but_the_log(tmp_path):
    learned_run(tmp_path / "run")
    alone = tmp_path / "alone"
    alone.mkdir()
    for f in log_files(tmp_path / "run"):
        shutil.copy(f, alone / f.name)
    shutil.rmtree(tmp_path / "run")  # every other file of the run is gone
    paths = plot_run(alone, window=5)
    assert [p.name for p in paths] == [
        "fig3_reward.png",
        "fig4_weights.png",
        "fig5_path_initial.png",
        "fig6_path_learned.png",
    ]
    for p in paths:
        assert p.parent == alone
        _png_ok(p)


def test_plot_rewards_over_several_seeds_and_errors(tmp_path):
    logs = [read_log(learned_run(tmp_path / f"s{s}", seed=s)) for s in (1, 2)]
    _png_ok(plot_rewards(logs, tmp_path / "fig3.png", window=4))
    with pytest.raises(PathplanError, match="no log"):
        plot_run(tmp_path)  # the parent holds no log of its own
    with pytest.raises(PathplanError, match="window"):
        plot_rewards(logs, tmp_path / "x.png", window=0)


def test_plot_episode_marks_collisions(tmp_path):
    world, exp = small_world(), experiment()
    ep = rollout(Scene.build(world, exp), np.ones(3), 5.0, exp.reward, None)
    _png_ok(plot_episode(world, ep, tmp_path / "ep.png", "deterministic"))


def _log_with_known_rewards(tmp_path, n=200):
    b = synthetic_batch(n, 0)
    b.R[:n] = np.arange(n) % 10  # window means are hand-computable
    b.arrived[:n] = np.arange(n) >= 100
    b.collided[:n] = False
    b.collided[np.arange(n) % 4 == 0, 0] = True
    b.steps[:n] = np.maximum(b.steps[:n], 1)
    write_synthetic(tmp_path, [b])
    return read_log(tmp_path), b


def test_summary_numbers(tmp_path):
    log, b = _log_with_known_rewards(tmp_path)
    s = summary(log, window=20, points=10)
    assert s["episodes"] == 200 and (s["first"], s["last"]) == (0, 199)
    assert s["window"] == 20
    assert s["first_window_R"] == pytest.approx(4.5)  # mean of 0..9 twice
    assert s["last_window_R"] == pytest.approx(4.5)
    assert s["curve_window"] == 20 and s["curve"] == pytest.approx([4.5] * 10)
    assert s["last_window_arrival_rate"] == 1.0
    assert s["last_window_collision_rate"] == pytest.approx(0.25)
    assert s["b_final"] == b.b_after[199].tolist()
    assert s["wall_duration"] is not None and s["notes"] == []


def test_sparkline():
    assert sparkline([0, 1, 2]) == "▁▅█"
    assert sparkline([3, 3]) == "▄▄"
    assert sparkline([0, float("nan"), 10]) == "▁ █"
    assert sparkline([5], lo=0, hi=10) == "▅"
    assert sparkline([]) == ""


def test_export_csv_matches_log(tmp_path):
    log, b = _log_with_known_rewards(tmp_path / "r")
    path = export_csv(log, tmp_path / "e.csv")
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 200
    for i in (0, 57, 150):
        r = rows[i]
        assert int(r["index"]) == i and int(r["steps"]) == b.steps[i]
        assert r["arrival_time"] == (str(b.steps[i]) if b.arrived[i] else "")
        assert float(r["R"]) == b.R[i] and float(r["b3_after"]) == b.b_after[i, 2]
        assert int(r["n_collisions"]) == len(b.collision_steps(i))


def test_episode_gif_has_a_frame_per_step(tmp_path):
    log, b = _log_with_known_rewards(tmp_path / "r", n=20)
    k = 3
    path = episode_gif(log, k, tmp_path / "ep.gif", fps=10, dpi=40)
    with Image.open(path) as im:
        assert im.format == "GIF" and im.n_frames == b.steps[k] + 1
    with pytest.raises(PathplanError, match="not in the log"):
        episode_gif(log, 999, tmp_path / "no.gif")
