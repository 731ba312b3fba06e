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


# ------------------------------------------------------------------ legibility at the size a user sees
@pytest.fixture
def saved(monkeypatch):
    """The figures a plot function would save, kept open for inspection instead."""
    from pathplan_cli.analysis import plots

    figs = []
    monkeypatch.setattr(plots, "_save", lambda fig, path: figs.append(fig) or path)
    yield figs
    import matplotlib.pyplot as plt

    for fig in figs:
        plt.close(fig)


def _boxes(fig, texts):
    renderer = fig.canvas.get_renderer()
    return [t.get_window_extent(renderer) for t in texts]


def test_fig5_step_labels_do_not_overlap(saved):
    """fig1 at b = (1, 1, 1): the collision label t=15 sat on 14, and 20 on 21 at the goal."""
    from pathplan_cli import config

    world, exp = config.load_world("fig1"), config.load_experiment("paper")
    ep = rollout(Scene.build(world, exp), np.ones(3), 5.0, exp.reward, None)
    assert list(ep.collision_steps) == [15] and ep.arrival_time == 21
    plot_episode(world, ep, "unused.png")
    (fig,) = saved
    texts = [t for t in fig.axes[0].texts if t.get_text()]
    labels = [t.get_text() for t in texts]
    assert {"0", "21", "t=15"} <= set(labels) and "15" not in labels
    boxes = _boxes(fig, texts)
    for i, a in enumerate(boxes):
        for j in range(i):
            assert not a.overlaps(boxes[j]), (labels[i], labels[j])


def _fake_sweep(worlds, keys):
    from types import SimpleNamespace

    recs, rows, curves = [], [], []
    for i, w in enumerate(worlds):
        for seed in (0, 1):
            recs.append(SimpleNamespace(world=w, params={"learning.seed": seed, "policy.temperature": 2.5 * (i % 3)}))
            rows.append({"R_last": 5.0 + i + 0.1 * seed, "R_before": 4.0})
            curves.append(np.linspace(4, 5 + i, 10))
    return recs, rows, curves


def test_sweep_figures_name_their_colours_and_read_at_their_size(saved, tmp_path):
    from pathplan_cli.analysis.sweep_report import figures

    worlds, keys = ["fig1", "narrow_passage", "box_and_door"], ["learning.seed", "policy.temperature"]
    figures(tmp_path, keys, *_fake_sweep(worlds, keys), window=100)
    curves, final = saved[0], saved[1]
    for ax in curves.axes:
        if ax.get_visible():
            assert min(t.get_fontsize() for t in ax.get_legend().get_texts()) >= 8
    (legend,) = final.legends  # "a colour per world": which colour is which world
    assert [t.get_text() for t in legend.get_texts()] == worlds
    for ax in final.axes:
        ticks = ax.get_xticklabels()
        assert ticks and all(t.get_fontsize() >= 9 and t.get_rotation() == 0 for t in ticks)


def test_fig8_says_how_often_the_field_is_sampled(saved, tmp_path):
    from runs_helpers import SMALL, invoke

    from pathplan_cli.analysis.plots import plot_field_cells
    from pathplan_cli.runlog.field import read_fields

    (tmp_path / "w.yaml").write_text(SMALL)
    res = invoke("learn", tmp_path / "w.yaml", "-n", 2000, "--weight-field", "2,2", "--out", tmp_path / "r", "-q",
                 "--no-plots")  # fmt: skip
    assert res.exit_code == 0, res.output
    plot_field_cells(read_log(tmp_path / "r"), read_fields(tmp_path / "r"), "unused.png")
    (fig,) = saved
    assert "sampled every 10,000 episodes" in fig._suptitle.get_text()
    for ax in fig.axes:
        assert all(line.get_marker() == "o" for line in ax.get_lines())  # each sample drawn, not only the lines
