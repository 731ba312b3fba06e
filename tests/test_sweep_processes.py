"""A sweep's processes: pool workers end with their driver; a killed worker's runs are run again; an unreachable
Ray cluster is refused at once."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from runs_helpers import invoke, refused
from test_sweep_spec import write_spec

from pathplan_cli.config import load_sweep
from pathplan_cli.runs import training
from pathplan_cli.runs.executors import ray_available

SPEC = "name: t\nworlds: ['worlds/*.yaml']\nepisodes: 40000\ngrid:\n  learning.seed: [0, 1]\n"


def _children(pid: int) -> list[int]:
    out = subprocess.run(["ps", "-o", "pid=", "--ppid", str(pid)], capture_output=True, text=True).stdout
    return [int(p) for p in out.split()]


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[-1].split()[0] != "Z"  # a zombie has ended
    except FileNotFoundError:
        return False


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="reads /proc")
def test_pool_workers_end_when_the_sweep_is_killed_and_a_rerun_works(tmp_path):
    spec = write_spec(tmp_path, SPEC)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "pathplan_cli", "sweep", str(spec), "--out", str(out), "--workers", "2", "-q"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 180
    while len(list(out.glob("*/*/log-0000.mcap"))) < 2 and time.time() < deadline:
        time.sleep(0.05)
    workers = _children(proc.pid)
    assert len(workers) >= 2, workers  # the pool (and multiprocessing's resource tracker)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    deadline = time.time() + 30
    while any(_alive(p) for p in workers) and time.time() < deadline:
        time.sleep(0.1)
    left = [p for p in workers if _alive(p)]
    for p in left:  # leave no process behind, whatever the outcome
        os.kill(p, signal.SIGKILL)
    assert not left, "pool workers outlived their driver"
    res = invoke("sweep", spec, "--out", out, "--workers", "2", "-q")  # at once: no run is locked by an orphan
    assert res.exit_code == 0, res.output
    assert len(list(out.glob("*/*/before.json"))) == 4


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="reads /proc")
def test_a_killed_pool_worker_s_runs_are_run_again_and_end_with_the_weights_of_plain_runs(tmp_path):
    spec = write_spec(tmp_path, SPEC)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "pathplan_cli", "sweep", str(spec), "--out", str(out), "--workers", "2", "-q",
           "--no-plots"]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 180
    while not list(out.glob("*/*/checkpoint.json")) and time.time() < deadline:
        time.sleep(0.05)  # a run has its first chunk
    workers = [p for p in _children(proc.pid) if "resource_tracker" not in Path(f"/proc/{p}/cmdline").read_text()]
    os.kill(workers[0], signal.SIGKILL)
    _, stderr = proc.communicate(timeout=600)
    assert proc.returncode == 0, stderr
    assert len(list(out.glob("*/*/before.json"))) == 4
    plain = tmp_path / "plain"
    for p in load_sweep(spec).points:
        training.train(training.create_run(p.world, p.experiment, plain / p.name))
    for f in plain.glob("*/*/weights.json"):  # bit for bit, the runs that were killed and resumed too
        assert json.loads(f.read_text())["final"] == json.loads((out / f.relative_to(plain)).read_text())["final"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.skipif(not ray_available(), reason="needs Ray (pip install 'pathplan[ray]')")
def test_an_unreachable_ray_address_is_refused_naming_it_and_makes_nothing(tmp_path):
    spec = write_spec(tmp_path, SPEC)
    out = tmp_path / "out"
    address = f"127.0.0.1:{_free_port()}"  # nothing listens there
    res = invoke("sweep", spec, "--out", out, "--executor", "ray", "--address", address, "-q")
    text = refused(res, f"--address {address}", "Ray", "ray start --head")
    assert len(text.splitlines()) <= 3, text  # the message, not Ray's log
    assert not out.exists()
