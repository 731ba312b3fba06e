"""Exit 2 for every error a user can cause, naming the input; exit 1 (and how to see why) for bugs."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from runs_helpers import SMALL, invoke

from pathplan_cli.cli import plan as plan_cmd


def flat(text: str) -> str:
    """Rich wraps at 80 columns: compare on single spaces."""
    return " ".join(text.split())


@pytest.fixture
def world(tmp_path):
    f = tmp_path / "small.yaml"
    f.write_text(SMALL)
    return f


@pytest.fixture
def run_dir(world, tmp_path):
    out = tmp_path / "run"
    res = invoke("learn", world, "-n", 1000, "-o", out, "-q", "--no-plots")
    assert res.exit_code == 0, res.output
    return out


def user_error(res, *names: str) -> None:
    text = flat(res.output)
    assert res.exit_code == 2, res.output
    assert "Traceback" not in res.output and "internal error" not in text
    for name in names:
        assert name in text, (name, text)


@pytest.mark.parametrize(
    "weights",
    ["1e308,1,1", "1,1e308,1e308", "1e307,1e307,1e307"],
)
@pytest.mark.parametrize("mode", [["-d"], ["--seed", "3"]])
def test_overflowing_weights_in_plan_are_a_user_error_without_numpy_warnings(weights, mode):
    res = invoke("plan", "-w", weights, *mode)
    user_error(res, "--weights", "1000000")  # refused at the weight-magnitude limit (config.limits)
    assert "RuntimeWarning" not in res.output


def test_overflowing_weights_in_evaluate_are_a_user_error():
    res = invoke("evaluate", "-w", "1e308,1,1", "-n", 10)
    user_error(res, "--weights", "1000000")
    assert "ZeroDivisionError" not in res.output


def test_an_output_path_that_cannot_be_written_is_exit_2_naming_it(run_dir, tmp_path):
    user_error(invoke("plan", "-d", "--plot", "/proc/nope/x.png"), "/proc/nope/x.png")
    user_error(invoke("replay", run_dir, "--export-csv", "/proc/nope/x.csv"), "/proc/nope/x.csv")
    user_error(invoke("replay", run_dir, "--gif", "/proc/nope/x.gif"), "/proc/nope/x.gif")


def test_a_run_directory_that_cannot_be_made_is_exit_2_naming_it(world):
    user_error(invoke("learn", world, "-n", 10, "-q", "-o", "/proc/nope"), "/proc/nope")


@pytest.mark.parametrize(
    "exc, words",
    [
        (PermissionError(13, "Permission denied", "/some/file.png"), ["/some/file.png", "Permission denied"]),
        (OSError(28, "No space left on device", "/full/disk.mcap"), ["/full/disk.mcap", "No space left on device"]),
        (OSError(28, "No space left on device"), ["No space left on device"]),
        (MemoryError(), ["not enough memory"]),
    ],
)
def test_os_and_memory_errors_anywhere_in_a_command_are_exit_2(monkeypatch, exc, words):
    def boom(*a, **k):
        raise exc

    monkeypatch.setattr(plan_cmd.render, "episode_table", boom)
    user_error(invoke("plan", "-d"), *words)


def test_a_bug_is_exit_1_and_says_how_to_see_the_traceback(monkeypatch):
    def boom(*a, **k):
        raise RuntimeError("kaboom")

    monkeypatch.setattr(plan_cmd.render, "episode_table", boom)
    monkeypatch.delenv("PATHPLAN_DEBUG", raising=False)
    res = invoke("plan", "-d")
    text = flat(res.output)
    assert res.exit_code == 1
    assert "internal error: RuntimeError: kaboom" in text and "PATHPLAN_DEBUG=1" in text
    assert "Traceback" not in res.output
    for how in (["--debug", "plan", "-d"], None):
        if how is None:
            monkeypatch.setenv("PATHPLAN_DEBUG", "1")
            how = ["plan", "-d"]
        res = invoke(*how)
        assert res.exit_code == 1 and "Traceback" in res.output and "kaboom" in res.output


def test_an_echoed_message_is_truncated(monkeypatch):
    from pathplan_cli.errors import PathplanError

    def boom(*a, **k):
        raise PathplanError("x" * 1_000_000)

    monkeypatch.setattr(plan_cmd.render, "episode_table", boom)
    res = invoke("plan", "-d")
    assert res.exit_code == 2 and len(res.output) < 5000 and "more characters" in res.output


def test_the_installed_entry_point_maps_errors_the_same_way(tmp_path):
    """The real process: exit codes and stderr as a user sees them (no CliRunner)."""
    env = {**os.environ, "PATHPLAN_DEBUG": ""}
    cmd = [sys.executable, "-m", "pathplan_cli"]
    r = subprocess.run([*cmd, "plan", "-d", "-w", "1e308,1,1"], capture_output=True, text=True, env=env)
    assert r.returncode == 2 and "--weights" in r.stderr and "Warning" not in r.stderr, r.stderr
    r = subprocess.run(
        [*cmd, "learn", "-n", "10", "-q", "-o", "/proc/nope"], capture_output=True, text=True, env=env, cwd=tmp_path
    )
    assert r.returncode == 2 and "/proc/nope" in r.stderr and "Traceback" not in r.stderr, r.stderr


def test_weights_that_overflow_e_v_are_refused_by_the_rollout_itself():
    """Learned weights are not bounded by the config limits (a run can drift), so the
    rollout that plan and evaluate use checks E_v itself."""
    import numpy as np

    from pathplan_cli.config import Experiment, load_world
    from pathplan_cli.core.objective import Scene
    from pathplan_cli.errors import PathplanError
    from pathplan_cli.learn.evaluate import checked_rollout

    scene = Scene.build(load_world("fig1"), Experiment())
    with pytest.raises(PathplanError, match="overflows"):
        checked_rollout(scene, Experiment(), np.array([1e308, 1.0, 1.0]))


def test_an_error_message_keeps_its_square_brackets():
    """Messages are printed as text, not Rich markup: "pathplan[ray]" must not lose "[ray]"."""
    from pathplan_cli.cli.app import fail
    from pathplan_cli.cli.console import err
    from pathplan_cli.errors import PathplanError

    with err.capture() as cap:
        fail(PathplanError("Ray is not installed: pip install 'pathplan[ray]'"))
    assert "pathplan[ray]" in cap.get()
