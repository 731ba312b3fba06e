"""Shared by the data-safety, resume-integrity and disk tests: a tiny world, the CLI, file snapshots."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from typer.testing import CliRunner

from pathplan_cli.cli.app import app

SMALL = """
name: small
arena: {width: 60, height: 40}
start: [8, 20]
goal: [52, 20]
goal_radius: 3
candidates: {v_max: 4, step: 1}
max_steps: 40
obstacles:
  - {type: polygon, vertices: [[28, 14], [34, 21], [27, 24]]}
"""


def invoke(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def snapshot(*dirs: Path) -> dict[str, str]:
    """sha256 of every file under ``dirs`` (a refused command must leave them all as they were)."""
    out = {}
    for d in dirs:
        for p in sorted(Path(d).rglob("*")):
            if p.is_file():
                out[str(p)] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def refused(res, *words: str) -> str:
    """Exit 2, no traceback, a message holding every word; returns the message."""
    text = res.output
    assert res.exit_code == 2, (res.exit_code, text, res.exception)
    assert "Traceback" not in text and "internal error" not in text
    for w in words:
        assert w in text, (w, text)
    return text


def make_run(tmp_path: Path, n: int = 2000, name: str = "run", *extra) -> Path:
    world = tmp_path / "small.yaml"
    world.write_text(SMALL)
    out = tmp_path / name
    res = invoke("learn", world, "--episodes", n, "--out", out, "--quiet", "--no-plots", *extra)
    assert res.exit_code == 0, res.output
    return out


def weights(run: Path) -> dict:
    return json.loads((run / "weights.json").read_text())
