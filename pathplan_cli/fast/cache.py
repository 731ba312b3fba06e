"""Where numba caches the compiled path: a directory named by a hash of every source it compiles.

numba keys a function's cache on that function's own file only, so a kernel whose callee lives in
another file (``loop.episodes`` calling ``step``, ``bounds``, ``learning``, ``geometry``; those
compiling :mod:`pathplan_cli.planar`) would load its old compiled callee after an edit. Naming the
directory by the hash of all of them (and numba's version) makes any edit a fresh, empty cache.
A ``NUMBA_CACHE_DIR`` the user set is left alone (docs/model.md, section 9).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numba
from numba.core import config

FAST = Path(__file__).resolve().parent
KEEP = 3  # caches of other sources kept beside the current one (e.g. for switching branches)


def sources() -> list[Path]:
    """Every file whose code the compiled path compiles: ``fast/*.py`` and ``planar.py``."""
    return sorted(FAST.glob("*.py")) + [FAST.parent / "planar.py"]


def source_key(files: list[Path]) -> str:
    """A hash of the files' names and bytes and of numba's version."""
    h = hashlib.sha256(numba.__version__.encode())
    for f in files:
        h.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def _writable(path: Path) -> bool:
    """numba's own test of a cache directory: create it, write a file in it."""
    try:
        path.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()
    except OSError:
        return False
    return True


def _prune(parent: Path, current: Path) -> None:
    """Delete all but the ``KEEP`` most recently used caches of other sources."""
    others = [p for p in parent.glob("numba-*") if p != current and p.is_dir()]
    others.sort(key=lambda p: p.stat().st_mtime, reverse=True)
    for old in others[KEEP:]:
        shutil.rmtree(old, ignore_errors=True)


def keyed_dir() -> Path:
    """The cache directory: ``fast/__pycache__/numba-<key>``, else the user's cache, else a fresh temporary one."""
    name = "numba-" + source_key(sources())
    user = Path(os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache")) / "pathplan"  # never raises
    for parent in (FAST / "__pycache__", user):
        path = parent / name
        fresh = not path.exists()
        if _writable(path):
            os.utime(path)
            if fresh:
                _prune(parent, path)
            return path
    return Path(tempfile.mkdtemp(prefix=name + "-"))


@contextmanager
def keyed_cache():
    """Within the block, ``@njit(cache=True)`` caches into :func:`keyed_dir`, unless the user chose a directory.

    numba picks a function's cache directory when it is decorated (``numba.config.CACHE_DIR``), so the
    compiled modules must be imported inside the block; the setting is restored afterwards.
    """
    before = config.CACHE_DIR
    if not before:
        config.CACHE_DIR = str(keyed_dir())
    try:
        yield
    finally:
        config.CACHE_DIR = before
