"""``checkpoint.json`` checked field by field, and the run's inputs checked against it.

Besides the learner's state (:meth:`LearnerState.to_dict`) a checkpoint holds

* ``inputs``: per input file (``world.yaml``, ``experiment.yaml``) its sha256
  and its parsed content as the run started, so a resume can say which field
  of which file was edited since;
* ``totals``: the run's ``initial`` weights, and ``wall_seconds`` and
  ``collision_episodes`` over every session up to the checkpoint's episode.

:func:`parse` accepts only a checkpoint that can be resumed exactly; anything
else is a :class:`PathplanError` naming the file and the field.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from pathplan_cli.config import read_yaml
from pathplan_cli.errors import PathplanError
from pathplan_cli.learn.reinforce import LearnerState

INPUT_FILES = ("world.yaml", "experiment.yaml")
MUTABLE = {("experiment.yaml", "learning.episodes")}
"""Fields a resume may find changed: ``--episodes`` (or the same edit by hand)."""


def _num(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _int(x: Any, lo: int, hi: int | None = None) -> bool:
    return isinstance(x, int) and not isinstance(x, bool) and x >= lo and (hi is None or x <= hi)


def _vec3(x: Any) -> bool:
    return isinstance(x, list) and len(x) == 3 and all(_num(v) for v in x)


def _terms(x: Any) -> bool:
    """One weight per column of the objective: 3, or a team's 3 to 5 (docs/model.md section 13)."""
    return isinstance(x, list) and len(x) in (3, 4, 5) and all(_num(v) for v in x)


def _weights(x: Any) -> bool:
    """3 numbers (a team's 3 to 5: one per column of its objective), or a weight field's rows of 3
    (at most MAX_FIELD_CELLS^2 of them), or a team's per-robot rows of 3 to 5 (at most MAX_ROBOTS)."""
    from pathplan_cli.config.limits import MAX_FIELD_CELLS, MAX_ROBOTS

    if _terms(x):
        return True
    if isinstance(x, list) and 0 < len(x) <= MAX_ROBOTS and all(_terms(r) for r in x):
        return len({len(r) for r in x}) == 1
    return isinstance(x, list) and 0 < len(x) <= MAX_FIELD_CELLS**2 and all(_vec3(r) for r in x)


def _rng_ok(r: Any) -> bool:
    if not (isinstance(r, dict) and r.get("bit_generator") == "PCG64" and isinstance(r.get("state"), dict)):
        return False
    s = r["state"]
    return (
        _int(s.get("state"), 0, 2**128 - 1)
        and _int(s.get("inc"), 0, 2**128 - 1)
        and s["inc"] % 2 == 1
        and r.get("has_uint32") in (0, 1)
        and _int(r.get("uinteger"), 0, 2**32 - 1)
    )


def record(run_dir: Path) -> dict:
    """The ``inputs`` entry for the run's input files as they are now."""
    out = {}
    for name in INPUT_FILES:
        path = run_dir / name
        out[name] = {"sha256": hashlib.sha256(path.read_bytes()).hexdigest(), "doc": read_yaml(path)}
    return out


def parse(text: str, path: Path) -> tuple[LearnerState, dict, dict]:
    """``(state, inputs, totals)`` from a checkpoint's text, every field checked."""
    try:
        d = json.loads(text)
    except ValueError as err:
        raise PathplanError(f"{path}: not valid JSON ({err})") from None
    if not isinstance(d, dict):
        raise PathplanError(f"{path}: expected a JSON object")
    checks = {
        "b": (_weights, "3 finite numbers (a team's 3 to 5, or rows of 3 for a weight field, of 3 to 5 per robot)"),
        "episode": (lambda x: _int(x, 0), "an integer >= 0"),
        "baseline": (_num, "a finite number"),
        "grad": (_weights, "3 finite numbers (a team's 3 to 5, or rows of 3 for a weight field, of 3 to 5 per robot)"),
        "rng": (_rng_ok, "a PCG64 generator state"),
        "inputs": (_inputs_ok, "the sha256 and content of world.yaml and experiment.yaml"),
        "totals": (_totals_ok, "initial (3 numbers, a team's 3 to 5), wall_seconds >= 0 and collision_episodes >= 0"),
    }
    for key, (ok, what) in checks.items():
        if key not in d:
            raise PathplanError(f"{path}: field {key!r} is missing (a damaged checkpoint)")
        if not ok(d[key]):
            raise PathplanError(f"{path}: field {key!r} must be {what} (a damaged checkpoint)")
    if np.shape(d["b"]) != np.shape(d["grad"]):
        raise PathplanError(f"{path}: fields 'b' and 'grad' differ in shape (a damaged checkpoint)")
    if d["totals"]["collision_episodes"] > d["episode"]:
        raise PathplanError(f"{path}: field 'totals' counts more collision episodes than episodes")
    try:
        state = LearnerState.from_dict(d)
    except (ValueError, TypeError, KeyError, OverflowError) as err:
        raise PathplanError(f"{path}: field 'rng' is not a usable generator state ({err})") from None
    return state, d["inputs"], d["totals"]


def _inputs_ok(x: Any) -> bool:
    return isinstance(x, dict) and all(
        isinstance(x.get(n), dict)
        and isinstance(x[n].get("sha256"), str)
        and len(x[n]["sha256"]) == 64
        and isinstance(x[n].get("doc"), dict)
        for n in INPUT_FILES
    )


def _totals_ok(x: Any) -> bool:
    return (
        isinstance(x, dict)
        and _num(x.get("wall_seconds"))
        and x["wall_seconds"] >= 0
        and _int(x.get("collision_episodes"), 0)
        and _terms(x.get("initial"))
    )


def to_text(state: LearnerState, inputs: dict, totals: dict) -> str:
    return json.dumps({**state.to_dict(), "inputs": inputs, "totals": totals})


def diff(old: Any, new: Any, where: str = "") -> list[str]:
    """Dotted paths of the fields that differ between two parsed YAML documents."""
    if isinstance(old, dict) and isinstance(new, dict):
        out = []
        for k in sorted(set(old) | set(new), key=str):
            key = f"{where}.{k}" if where else str(k)
            if k not in old or k not in new:
                out.append(key)
            else:
                out += diff(old[k], new[k], key)
        return out
    if isinstance(old, list) and isinstance(new, list):
        if len(old) != len(new):
            return [f"{where or '(top)'} (length {len(old)} -> {len(new)})"]
        return [f for i, (a, b) in enumerate(zip(old, new)) for f in diff(a, b, f"{where}[{i}]")]
    return [] if old == new else [where or "(top)"]


def verify_inputs(run_dir: Path, inputs: dict) -> None:
    """Refuse a run whose input files changed since the checkpoint (only :data:`MUTABLE` may)."""
    for name in INPUT_FILES:
        path = run_dir / name
        try:
            raw = path.read_bytes()
        except OSError as err:
            raise PathplanError(f"{path}: cannot read ({err.strerror or err})") from None
        if hashlib.sha256(raw).hexdigest() == inputs[name]["sha256"]:
            continue
        changed = [f for f in diff(inputs[name]["doc"], read_yaml(path)) if (name, f) not in MUTABLE]
        if changed:
            shown = ", ".join(changed[:5]) + (f" and {len(changed) - 5} more" if len(changed) > 5 else "")
            raise PathplanError(
                f"{path} changed since the run started ({shown}); a resume must continue on the same inputs "
                "(only --episodes may change): restore the file or start a new run"
            )
