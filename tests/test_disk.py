"""Disk and time: a run states its projected log size and time, refuses (exit 2) one that does not
fit or takes over a day unless --force, and a disk that fills mid-run leaves a resumable run."""

import errno
import json
import os
import resource
import signal
import subprocess
import sys
from collections import namedtuple

import pytest
from runs_helpers import SMALL, invoke, make_run, refused, snapshot, weights

from pathplan_cli.runlog import read_log
from pathplan_cli.runs import rundir

Usage = namedtuple("Usage", "total used free")


@pytest.fixture
def world(tmp_path):
    f = tmp_path / "w.yaml"
    f.write_text(SMALL)
    return f


def test_learn_prints_its_estimate(world, tmp_path):
    res = invoke("learn", world, "-n", 3000, "-o", tmp_path / "r", "-q", "--no-plots")
    assert res.exit_code == 0
    assert "3,000 episodes: about " in res.output and " of log, about " in res.output
    logged = sum(p.stat().st_size for p in (tmp_path / "r").glob("log-*.mcap"))
    line = next(x for x in res.output.splitlines() if "of log" in x)  # within a factor 2 of the log:
    size = line.split("about ")[1].split(" of log")[0]
    value, unit = size.split()
    projected = float(value) * {"bytes": 1, "kB": 1e3, "MB": 1e6, "GB": 1e9}[unit]
    assert logged / 2 < projected < logged * 2, (projected, logged)


def test_a_log_that_does_not_fit_is_refused_before_anything_is_written(world, tmp_path, monkeypatch):
    from pathplan_cli.runs import estimate

    monkeypatch.setattr(estimate.shutil, "disk_usage", lambda p: Usage(10**6, 10**6 - 1000, 1000))
    out = tmp_path / "r"
    refused(invoke("learn", world, "-n", 3000, "-o", out, "-q"), "of log but", "free", "--force")
    assert not out.exists()
    res = invoke("learn", world, "-n", 3000, "-o", out, "-q", "--no-plots", "--force")
    assert res.exit_code == 0, res.output


def test_a_resume_that_does_not_fit_is_refused_and_changes_nothing(tmp_path, monkeypatch):
    from pathplan_cli.runs import estimate

    run = make_run(tmp_path, 2000)
    before = snapshot(run)
    monkeypatch.setattr(estimate.shutil, "disk_usage", lambda p: Usage(10**6, 10**6 - 1000, 1000))
    refused(invoke("learn", "--resume", run, "-n", 4000, "-q"), "of log but", "--force")
    assert snapshot(run) == before


def test_a_run_over_a_day_needs_force(world, tmp_path, monkeypatch):
    from pathplan_cli.runs import estimate

    monkeypatch.setattr(estimate, "MAX_HOURS", 1e-9)
    out = tmp_path / "r"
    refused(invoke("learn", world, "-n", 3000, "-o", out, "-q"), "would take about", "--force")
    assert not out.exists()
    assert invoke("learn", world, "-n", 3000, "-o", out, "-q", "--no-plots", "--force").exit_code == 0


def _limit_file_size():
    resource.setrlimit(resource.RLIMIT_FSIZE, (400_000, 400_000))
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails with EFBIG instead


def test_a_disk_that_fills_mid_run_is_exit_2_and_resumable(world, tmp_path):
    run = tmp_path / "r"
    cmd = [sys.executable, "-m", "pathplan_cli", "learn", str(world), "-n", "20000", "-o", str(run)]
    cmd += ["-q", "--no-plots", "--checkpoint-every", "2000"]
    res = subprocess.run(cmd, capture_output=True, text=True, preexec_fn=_limit_file_size, timeout=300)
    assert res.returncode == 2, (res.returncode, res.stderr)
    assert f"disk full while writing {run / 'log-0000.mcap'}" in " ".join(res.stderr.split())
    assert "Traceback" not in res.stderr
    assert not [p.name for p in run.iterdir() if ".tmp" in p.name]
    from pathplan_cli.runs.checkpoint import parse

    state, _, totals = parse((run / "checkpoint.json").read_text(), run / "checkpoint.json")
    assert 0 < state.episode < 20000
    assert weights(run)["episodes"] == state.episode and weights(run)["final"] == state.b.tolist()
    assert len(read_log(run)) >= state.episode  # the log holds every episode the checkpoint counts
    res = invoke("learn", "--resume", run, "-q", "--no-plots")
    assert res.exit_code == 0, res.output
    full = make_run(tmp_path, 20000, "full")
    assert weights(run)["final"] == weights(full)["final"]  # bit for bit as never interrupted
    assert weights(run)["collision_episodes"] == weights(full)["collision_episodes"]


def test_a_checkpoint_write_on_a_full_disk_keeps_the_old_one(tmp_path, monkeypatch):
    run = make_run(tmp_path, 1000)
    before = snapshot(run)
    state, inputs, totals = rundir.load_checkpoint(run)

    def full(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(rundir.os, "fsync", full)
    with pytest.raises(Exception, match="disk full while writing .*checkpoint.json"):
        rundir.save_checkpoint(run, state, inputs, totals)
    assert snapshot(run) == before and not list(run.glob("*.tmp"))
    json.loads((run / "checkpoint.json").read_text())
