"""numba's cache of the compiled path is keyed on every source it compiles, so an edit never runs stale code.

numba keys a function's cache on its own file only: ``geometry.segment_clearance`` calls
``segments_intersect``, compiled from ``planar.py``; editing ``planar.py`` alone used to leave the
cached ``segment_clearance`` with the old predicate compiled in. Each run here is a fresh process
on a copy of the package, so numba loads from disk what an earlier process saved.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pathplan_cli.fast import cache

REPO = Path(__file__).resolve().parent.parent

# A segment through a square: clearance 0 while segments_intersect sees the crossing; 1 (the ends'
# and the corners' distance to the square and to the segment) if it never does.
CLEARANCE = """
import json, numpy as np, pathplan_cli
from numba.core import config
from pathplan_cli.fast import geometry, loop
vx = np.array([4.0, 6.0, 6.0, 4.0]); vy = np.array([4.0, 4.0, 6.0, 6.0])
d = geometry.segment_clearance(3.0, 5.0, 7.0, 5.0, 10.0, 10.0, 0.0, vx, vy, np.array([0, 4]), np.zeros((0, 3)))
print(json.dumps({"d": d, "package": pathplan_cli.__file__, "loop": loop.episodes.stats.cache_path,
                  "planar": geometry.segments_intersect.stats.cache_path, "config": config.CACHE_DIR,
                  "hits": sum(geometry.segment_clearance.stats.cache_hits.values())}))
"""

NEVER_INTERSECT = """

def segments_intersect(p1x, p1y, p2x, p2y, q1x, q1y, q2x, q2y):  # an edit of the callee only
    return False
"""


def copy_package(root: Path) -> Path:
    shutil.copytree(REPO / "pathplan_cli", root / "pathplan_cli", ignore=shutil.ignore_patterns("__pycache__"))
    return root / "pathplan_cli"


def run(root: Path, script: str = CLEARANCE, **env) -> dict:
    base = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    res = subprocess.run(
        [sys.executable, "-c", script],
        cwd=root,
        env={**base, "PYTHONPATH": str(root), **env},
        capture_output=True,
        text=True,
    )
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout.splitlines()[-1])
    assert out.get("package", str(root / "pathplan_cli")).startswith(str(root)), out
    return out


def test_an_edit_of_a_callee_in_another_file_is_compiled_not_loaded_stale(tmp_path):
    pkg = copy_package(tmp_path)
    first = run(tmp_path)
    assert first["d"] == 0.0 and first["hits"] == 0
    assert run(tmp_path) == {**first, "hits": 1}  # loaded from the cache: same directory, same answer
    with open(pkg / "planar.py", "a") as f:
        f.write(NEVER_INTERSECT)
    edited = run(tmp_path)
    assert edited["d"] == 1.0 and edited["hits"] == 0
    assert edited["loop"] != first["loop"]  # geometry.py and loop.py unchanged: a new directory all the same
    assert Path(edited["loop"]).parent == Path(edited["planar"]).parent
    assert Path(edited["loop"]).parent.parent == pkg / "fast" / "__pycache__"
    assert edited["config"] == ""  # restored after the compiled modules were decorated


@pytest.mark.parametrize("name", [p.name for p in cache.sources()])
def test_the_key_changes_with_each_compiled_source(tmp_path, name):
    files = [tmp_path / p.name for p in cache.sources()]
    for src, dst in zip(cache.sources(), files):
        shutil.copy(src, dst)
    before = cache.source_key(files)
    edited = tmp_path / name
    edited.write_text(edited.read_text() + "# edited\n")
    assert cache.source_key(files) != before


DISPATCHERS = """
import importlib, inspect, json, pkgutil
from numba.core.registry import CPUDispatcher
import pathplan_cli.fast as fast
from pathplan_cli.fast import cache
found = []
for m in pkgutil.iter_modules(fast.__path__):
    mod = importlib.import_module("pathplan_cli.fast." + m.name)
    for obj in vars(mod).values():
        if isinstance(obj, CPUDispatcher):
            found.append([inspect.getfile(obj.py_func), obj.stats.cache_path])
print(json.dumps({"found": found, "sources": [str(p) for p in cache.sources()], "key": cache.source_key(cache.sources())}))
"""


def test_every_compiled_function_of_the_package_caches_under_the_key_of_all_its_sources(tmp_path):
    out = run(REPO, DISPATCHERS)
    fast = REPO / "pathplan_cli" / "fast"
    assert {str(p) for p in fast.glob("*.py")} <= set(out["sources"])
    assert len(out["found"]) > 30
    keyed = fast / "__pycache__" / ("numba-" + out["key"])
    for source, path in out["found"]:
        assert source in out["sources"]
        assert Path(path).parent == keyed, (source, path)


def test_a_numba_cache_dir_the_user_set_is_theirs(tmp_path):
    pkg = copy_package(tmp_path)
    out = run(tmp_path, NUMBA_CACHE_DIR=str(tmp_path / "mine"))
    assert Path(out["loop"]).parent == tmp_path / "mine"
    assert out["config"] == str(tmp_path / "mine")
    assert not list((pkg / "fast").glob("__pycache__/numba-*"))


def test_an_unwritable_package_caches_in_the_users_cache_then_in_a_temporary_directory(tmp_path):
    pkg = copy_package(tmp_path)
    (pkg / "fast" / "__pycache__").write_text("not a directory")  # unwritable even for root
    out = run(tmp_path, XDG_CACHE_HOME=str(tmp_path / "xdg"))
    assert Path(out["loop"]).parent.parent == tmp_path / "xdg" / "pathplan"
    assert out["d"] == 0.0
    (tmp_path / "blocked").write_text("not a directory")
    (tmp_path / "tmp").mkdir()
    out = run(tmp_path, XDG_CACHE_HOME=str(tmp_path / "blocked"), TMPDIR=str(tmp_path / "tmp"))
    assert Path(out["loop"]).parent.parent == tmp_path / "tmp"
    assert out["d"] == 0.0


def test_only_a_few_caches_of_other_sources_are_kept(tmp_path):
    old = [tmp_path / f"numba-{i}" for i in range(6)]
    for i, p in enumerate(old):
        p.mkdir()
        os.utime(p, (time.time() - 100 * (10 - i),) * 2)  # numba-5 the most recently used
    current = tmp_path / "numba-new"
    current.mkdir()
    (tmp_path / "other").mkdir()
    cache._prune(tmp_path, current)
    left = sorted(p.name for p in tmp_path.iterdir())
    assert left == sorted(["numba-new", "other"] + [f"numba-{i}" for i in range(6 - cache.KEEP, 6)])
