"""The import contracts in pyproject.toml hold, and they catch an upward import.

`make lint` runs the same contracts; this test makes `make test` fail too, and
shows on a copy of the package that an import against the layering breaks them.
"""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
LINT = Path(sys.executable).with_name("lint-imports")

pytestmark = pytest.mark.skipif(not LINT.exists(), reason="import-linter is not installed (pip install -e '.[dev]')")


def lint(root: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(LINT), "--no-cache", str(root / "pyproject.toml")],
        cwd=root,
        env={"PYTHONPATH": str(root), "PATH": "/usr/bin:/bin"},
        capture_output=True,
        text=True,
    )


def copy_tree(tmp_path: Path) -> Path:
    shutil.copytree(REPO / "pathplan_cli", tmp_path / "pathplan_cli", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(REPO / "pyproject.toml", tmp_path / "pyproject.toml")
    return tmp_path


def test_the_package_keeps_its_import_contracts(tmp_path):
    res = lint(copy_tree(tmp_path))
    assert res.returncode == 0, res.stdout + res.stderr


@pytest.mark.parametrize(
    ("module", "line", "broken"),
    [
        (
            "core/policy.py",
            "from pathplan_cli.runlog import read_log",
            "pathplan_cli.core is not allowed to import pathplan_cli.runlog",
        ),
        (
            "fast/__init__.py",
            "from pathplan_cli.learn import reinforce",
            "pathplan_cli.fast is not allowed to import pathplan_cli.learn",
        ),
        ("config/__init__.py", "import matplotlib", "do no I/O"),
        (
            "learn/evaluate.py",
            "import pettingzoo",
            "Only the environments and the CLI import gymnasium and pettingzoo BROKEN",
        ),
    ],
)
def test_an_upward_import_breaks_the_build(tmp_path, module, line, broken):
    root = copy_tree(tmp_path)
    f = root / "pathplan_cli" / module
    f.write_text(f.read_text() + f"\n\ndef _late():\n    {line}  # lazy, inside a function: still counted\n")
    res = lint(root)
    assert res.returncode != 0
    assert broken in " ".join((res.stdout + res.stderr).split())
