"""Jobs for the executor contract test (module level, so that a pool or Ray can ship them by reference)."""

from __future__ import annotations

import os
import signal
import socket
import time
from pathlib import Path


def echo(job, report, stop):
    """Reports half way and done, returns ``job * 10``; ``"boom"`` raises."""
    report(1, 2)
    if job == "boom":
        raise ValueError("boom")
    report(2, 2)
    return job * 10


def die_once(job, report, stop):
    """Kills its own process the first time (``job``: a marker file), returns 7 when run again."""
    marker = Path(job)
    if not marker.exists():
        marker.touch()
        os.kill(os.getpid(), signal.SIGKILL)
    return 7


def die(job, report, stop):
    """Kills its own process every time."""
    os.kill(os.getpid(), signal.SIGKILL)


def where(job, report, stop):
    """Sleeps ``job`` seconds; returns the Ray node it ran on (or host and process), and its process id."""
    time.sleep(job)
    try:
        import ray

        node = ray.get_runtime_context().get_node_id() if ray.is_initialized() else None
    except ImportError:
        node = None
    return node or socket.gethostname(), os.getpid()
