"""Every documented command runs again as written: `make demo`, the README's Quick start,
`learn --force` (the one way to start a run over), and a refused `learn` leaves nothing behind."""

from __future__ import annotations

import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest
from runs_helpers import SMALL, invoke, make_run, refused, snapshot

ROOT = Path(__file__).resolve().parent.parent
needs_make = pytest.mark.skipif(shutil.which("make") is None, reason="make is not installed")


@needs_make
def test_make_demo_installs_the_package_alone_and_test_the_dev_tools():
    def recipe(target: str) -> list[str]:
        res = subprocess.run(["make", "-n", "-B", target], cwd=ROOT, capture_output=True, text=True, check=True)
        return [line for line in res.stdout.splitlines() if "pip install" in line and "--upgrade pip" not in line]

    assert recipe("demo") == [".venv/bin/python -m pip install --quiet -e ."]
    assert any("'.[dev,ray,baselines]'" in line for line in recipe("test"))
    assert any("'.[dev,ray,baselines]'" in line for line in recipe("lint"))


@needs_make
def test_make_demo_runs_twice_each_time_into_a_new_directory(tmp_path):
    """The demo's own recipe, twice in a row; ``BIN`` is a ``pathplan`` that learns 1,000
    episodes instead of 10^6 (the flags are appended: the last ``-n`` wins)."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    fake = bin_dir / "pathplan"
    fake.write_text(
        f'#!/bin/sh\nif [ "$1" = learn ]; then exec {sys.executable} -m pathplan_cli "$@" -n 1000 -q; fi\n'
        f'exec {sys.executable} -m pathplan_cli "$@"\n'
    )
    fake.chmod(0o755)
    work = tmp_path / "work"
    work.mkdir()
    (work / "pyproject.toml").write_text("")
    stamp = work / "stamp"
    stamp.write_text("")  # installed: make runs the demo's recipe only
    cmd = ["make", "-f", str(ROOT / "Makefile"), "-C", str(work), "demo", f"BIN={bin_dir}", f"STAMP={stamp}"]
    for k in range(2):
        if k:
            t = time.strftime("%Y%m%d-%H%M%S")
            while time.strftime("%Y%m%d-%H%M%S") == t:  # the directory's name is the time to the second
                time.sleep(0.05)
        res = subprocess.run(cmd, capture_output=True, text=True)
        assert res.returncode == 0, res.stdout + res.stderr
    runs = sorted((work / "runs").iterdir())
    assert len(runs) == 2 and all(re.fullmatch(r"demo-\d{8}-\d{6}", d.name) for d in runs)
    for d in runs:
        assert (d / "plan.png").stat().st_size > 10_000
        assert json.loads((d / "weights.json").read_text())["episodes"] == 1000
        assert (d / "fig3_reward.png").is_file()


def _quick_start() -> list[list[str]]:
    text = (ROOT / "README.md").read_text()
    block = text.split("## Quick start", 1)[1].split("```sh", 1)[1].split("```", 1)[0]
    lines = [line.split("#", 1)[0].strip() for line in block.strip().splitlines()]
    assert lines and all(line.startswith(".venv/bin/pathplan ") for line in lines), lines
    return [shlex.split(line)[1:] for line in lines]


def test_the_readme_quick_start_runs_twice_as_written(tmp_path):
    env = {**os.environ, "COLUMNS": "200"}
    for k in range(2):
        outputs = []
        for args in _quick_start():
            res = subprocess.run(
                [sys.executable, "-m", "pathplan_cli", *args], cwd=tmp_path, env=env, capture_output=True, text=True
            )
            assert res.returncode == 0, (k, args, res.stdout + res.stderr)
            outputs.append(res.stdout + res.stderr)
        learned = next(o for a, o in zip(_quick_start(), outputs) if a[0] == "learn")
        assert ("--force: deleted the run (20,000 episodes done)" in learned) == (k == 1), learned
    run = tmp_path / "runs" / "quick"
    assert json.loads((run / "weights.json").read_text())["episodes"] == 20_000
    assert [p.name for p in run.glob("log-*.mcap")] == ["log-0000.mcap"]  # a new run, not an appended one
    assert (tmp_path / "path.png").is_file()


def test_learn_help_states_that_force_starts_a_run_over():
    res = invoke("learn", "--help")
    text = " ".join(res.output.replace("│", " ").split())
    assert "start over, deleting the run DIR holds" in text and "each file deleted is named" in text


def test_learn_force_starts_a_run_over_and_names_every_file_it_deletes(tmp_path):
    run = make_run(tmp_path, 2000)
    (run / "notes.txt").write_text("mine")
    (run / "fig3_reward.png").write_bytes(b"the old run's figure")
    old = (run / "log-0000.mcap").read_bytes()
    res = invoke("learn", tmp_path / "small.yaml", "-n", 1000, "--out", run, "-q", "--no-plots", "--force")
    assert res.exit_code == 0, res.output
    said = " ".join(res.output.split())
    assert f"--force: deleted the run (2,000 episodes done) in {run} to start over" in said
    for name in (
        "checkpoint.json",
        "experiment.yaml",
        "fig3_reward.png",
        "log-0000.mcap",
        "weights.json",
        "world.yaml",
    ):
        assert name in said
    assert "notes.txt" not in said and (run / "notes.txt").read_text() == "mine"
    assert not (run / "fig3_reward.png").exists()  # --no-plots: the old run's figure is gone, none drawn
    assert json.loads((run / "weights.json").read_text())["episodes"] == 1000
    assert (run / "log-0000.mcap").read_bytes() != old


def test_learn_force_deletes_nothing_when_refused(tmp_path):
    """A bad number, or another process working in the run: refused before anything is deleted."""
    run = make_run(tmp_path, 2000)
    before = snapshot(run)
    refused(invoke("learn", tmp_path / "small.yaml", "-n", 10, "-B", 3, "--out", run, "-q", "--force"), "--batch")
    assert snapshot(run) == before
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import fcntl, os, sys, time\n"
            f"fd = os.open({str(run / '.lock')!r}, os.O_RDWR | os.O_CREAT)\n"
            "fcntl.flock(fd, fcntl.LOCK_EX)\nprint('locked', flush=True)\ntime.sleep(120)",
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "locked"
        before = snapshot(run)
        refused(invoke("learn", tmp_path / "small.yaml", "-n", 1000, "--out", run, "-q", "--force"), "is in use")
        assert snapshot(run) == before
    finally:
        holder.kill()
        holder.wait()


def test_learn_refused_for_episodes_and_batch_leaves_nothing_and_the_fix_works(tmp_path):
    world = tmp_path / "small.yaml"
    world.write_text(SMALL)
    d = tmp_path / "D"
    refused(invoke("learn", world, "-n", 10, "--batch", 3, "--out", d, "-q", "--no-plots"), "--batch", "10", "3")
    assert not d.exists()
    res = invoke("learn", world, "-n", 12, "--batch", 3, "--out", d, "-q", "--no-plots")
    assert res.exit_code == 0, res.output
    assert json.loads((d / "weights.json").read_text())["episodes"] == 12
