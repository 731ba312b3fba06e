"""The CLI's tables: plain data in, Rich renderables out."""

import io
import math

from rich.console import Console

from pathplan_cli.cli import render


def text(renderable) -> str:
    console = Console(width=120, record=True, file=io.StringIO())
    console.print(renderable)
    return console.export_text()


EP = {
    "arrived": False,
    "arrival_time": None,
    "trajectory": [[0, 0], [1, 0], [2, 0], [2, 1]],
    "collision_steps": [2],
    "min_clearance": math.inf,
    "R": 1.0,
    "R_time": 0.0,
    "R_dist": 2.0,
}


def test_formatting_helpers():
    assert render.fmt(None) == "-" and render.fmt(math.inf) == "inf" and render.fmt(0.125, 1) == "0.1"
    assert render.pt([1.0, 2.5]) == "1,2.5"
    assert render.vec([1.0, 0.5, -2.0]) == "(1, 0.5, -2)"


def test_episode_table_reports_the_outcome_with_extra_rows_around_it():
    out = text(render.episode_table("episode 3", EP, before=[("first", "a")], after=[("last", "z")]))
    lines = [ln for ln in out.splitlines() if "│" in ln]
    assert "episode 3" in out
    assert "no (timeout after 3 steps)" in out and "t = 2" in out and "inf" in out
    assert "1.000  (R_time 0.000, R_dist 2.000)" in out
    assert "first" in lines[0] and "last" in lines[-1]


def test_episode_table_says_when_the_goal_was_reached():
    out = text(render.episode_table("x", {**EP, "arrived": True, "arrival_time": 3, "collision_steps": []}))
    assert "yes, at t = 3" in out and "none" in out


def test_steps_table_marks_colliding_moves():
    row = {
        "t": 0,
        "position": [0.0, 0.0],
        "velocity": [1.0, 2.0],
        "E_goal": 1.0,
        "E_smth": 2.0,
        "E_clsn": 3.0,
        "E_v": 6.0,
        "alt_velocity": [2.0, 1.0],
        "alt_E_v": 7.0,
        "pi": 0.5,
        "collision": True,
    }
    out = text(render.steps_table([row], 3.0))
    assert "T = 3" in out and "0*" in out and "1,2" in out and "7.0" in out


def test_bench_rounds_the_load_average():
    loop = {"world": "fig1", "K": 709, "mean_steps": 21.0, "repeats": 5, "episodes": 20000, "episodes_per_s": 1e4,
            "us_per_step": 2.0, "ns_per_candidate_step": 3.0, "projected_s_1e6": 50.0, "load_avg": 6.80029296875, "robots": 1}  # fmt: skip
    out = text(render.bench_table(loop, None, 2))
    assert "load average at start: 6.80; 2 cores" in out and "6.8002" not in out
    assert "load average at start: unknown" in text(render.bench_table({**loop, "load_avg": None}, None, 2))
