"""A real Ray cluster of two nodes on this machine, for the executor contract test.

``ray start --head`` and a second ``ray start --address`` (each 1 CPU, its own
temporary directory and ports), each launched in a process group of its own;
the cluster is ended by signalling those two groups, never by ``ray stop``
(which ends every Ray on the machine, other people's too).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

RAY = str(Path(sys.executable).with_name("ray"))
START_SECONDS = 120


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _node_args(temp: str) -> list[str]:
    """One node's options: 1 CPU, a small object store, its own temp dir and agent ports."""
    return [
        "--num-cpus", "1", "--object-store-memory", str(80 * 1024**2), "--temp-dir", temp,
        "--node-ip-address", "127.0.0.1", "--dashboard-agent-listen-port", str(free_port()),
        "--disable-usage-stats",
    ]  # fmt: skip


def _start(args: list[str], groups: list[int], log: Path) -> None:
    with open(log, "ab") as f:
        proc = subprocess.Popen([RAY, "start", *args], stdout=f, stderr=subprocess.STDOUT, start_new_session=True)
    groups.append(proc.pid)  # its process group: every process of the node, which stays in it
    if proc.wait(timeout=START_SECONDS) != 0:
        raise RuntimeError(f"ray start {' '.join(args)} failed: {log.read_text()[-2000:]}")


def _members(group: int) -> list[int]:
    out = subprocess.run(["ps", "-eo", "pid=,pgid="], capture_output=True, text=True).stdout.split("\n")
    return [int(p) for p, g in (line.split() for line in out if line.strip()) if int(g) == group]


def _end(groups: list[int]) -> list[int]:
    """SIGTERM every group, then SIGKILL what is left after 10 s; returns the pids that outlived both."""
    for sig, grace in ((signal.SIGTERM, 10.0), (signal.SIGKILL, 5.0)):
        for g in groups:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(g, sig)
        deadline = time.time() + grace
        while any(_members(g) for g in groups) and time.time() < deadline:
            time.sleep(0.2)
    return [p for g in groups for p in _members(g)]


@contextlib.contextmanager
def two_nodes() -> Iterator[str]:
    """``HOST:PORT`` of a running two-node cluster; every process of it is ended afterwards, even on failure."""
    temps = [tempfile.mkdtemp(prefix="rt", dir="/tmp") for _ in range(2)]  # short: Ray's socket paths must be
    groups: list[int] = []
    port = free_port()
    address = f"127.0.0.1:{port}"
    log = Path(temps[0]) / "start.log"
    try:
        head = ["--head", "--port", str(port), "--include-dashboard", "false"]
        _start([*head, *_node_args(temps[0])], groups, log)
        _start(["--address", address, *_node_args(temps[1])], groups, log)
        yield address
    finally:
        left = _end(groups)
        for t in temps:
            shutil.rmtree(t, ignore_errors=True)
        assert not left, f"Ray processes outlived the cluster: {left}"
