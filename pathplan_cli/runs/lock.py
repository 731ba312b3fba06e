"""One process at a time in a run directory: ``fcntl.flock`` on ``RUN/.lock``.

The lock file holds the owner's PID and is removed on release, so a refused
command leaves the run's files as they were. Re-entrant within a process (the
CLI holds it around ``start`` and ``train``, and ``train`` takes it too).
"""

from __future__ import annotations

import fcntl
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from pathplan_cli.errors import PathplanError

_held: dict[Path, int] = {}  # resolved run directory -> depth


def _holder(path: Path) -> str:
    try:
        pid = path.read_text().strip()
    except OSError:
        pid = ""
    return f"process {pid}" if pid.isdigit() else "another process"


@contextmanager
def run_lock(run_dir: Path) -> Iterator[None]:
    """Hold ``run_dir``'s lock for the ``with`` block, or raise ``PathplanError`` naming its holder."""
    key = Path(run_dir).resolve()
    if key in _held:
        _held[key] += 1
        try:
            yield
        finally:
            _held[key] -= 1
        return
    path = key / ".lock"
    while True:
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as err:
            raise PathplanError(f"{run_dir}: cannot lock the run directory ({err.strerror or err})") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise PathplanError(f"{run_dir} is in use by {_holder(path)}") from None
        try:  # the file we locked may have been removed by its last holder meanwhile: retry
            same = os.fstat(fd).st_ino == os.stat(path).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)
    os.ftruncate(fd, 0)
    os.write(fd, f"{os.getpid()}\n".encode())
    _held[key] = 1
    try:
        yield
    finally:
        del _held[key]
        try:
            path.unlink(missing_ok=True)
        finally:
            os.close(fd)
