"""A learning run's directory: resolved inputs, checkpoints and final weights.

    runs/<YYYYmmdd-HHMMSS>-<world>/
      world.yaml, experiment.yaml   the resolved inputs (every default written out)
      checkpoint.json               LearnerState, the inputs' hashes, totals (runs.checkpoint)
      weights.json                  initial and final weights, episodes done (written with it)
      .lock                         while a process works in it (runs.lock)
      log-*.mcap                    every episode (pathplan_cli.runlog)
      fig*.png                      plots (pathplan_cli.analysis.plots)

Files are replaced atomically (write, fsync, rename), so a run killed at any
moment leaves either the old or the new checkpoint, never half of one; a
failed write (a full disk) removes its temporary file.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

from pathplan_cli.config import Experiment, World, dump, parse, read_yaml
from pathplan_cli.errors import PathplanError
from pathplan_cli.learn.reinforce import LearnerState
from pathplan_cli.runs import checkpoint as ckpt
from pathplan_cli.runs.outputs import os_message


def new_run_dir(root: Path, world: World) -> Path:
    stamp = time.strftime("%Y%m%d-%H%M%S")
    base = root / f"{stamp}-{world.name}"
    path, k = base, 1
    while path.exists():
        k += 1
        path = Path(f"{base}-{k}")
    path.mkdir(parents=True)
    return path


def write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    try:
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as err:
        tmp.unlink(missing_ok=True)
        raise PathplanError(os_message(err, path)) from None


def save_inputs(run_dir: Path, world: World, experiment: Experiment) -> None:
    write_atomic(run_dir / "world.yaml", dump(world))
    write_atomic(run_dir / "experiment.yaml", dump(experiment))


def load_inputs(run_dir: Path) -> tuple[World, Experiment]:
    for name in ("world.yaml", "experiment.yaml"):
        if not (run_dir / name).is_file():
            raise PathplanError(f"{run_dir}: not a run directory (no {name})")
    world = parse(World, read_yaml(run_dir / "world.yaml"), str(run_dir / "world.yaml"))
    exp = parse(Experiment, read_yaml(run_dir / "experiment.yaml"), str(run_dir / "experiment.yaml"))
    return world, exp


def save_checkpoint(run_dir: Path, state: LearnerState, inputs: dict, totals: dict) -> None:
    """The checkpoint, then ``weights.json`` from the same state: the two always agree
    (a kill between the two renames is repaired by the next resume)."""
    write_atomic(run_dir / "checkpoint.json", ckpt.to_text(state, inputs, totals))
    save_weights(run_dir, state, totals)


def load_checkpoint(run_dir: Path) -> tuple[LearnerState, dict, dict]:
    """``(state, inputs, totals)``, every field checked (:func:`pathplan_cli.runs.checkpoint.parse`)."""
    path = run_dir / "checkpoint.json"
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise PathplanError(f"{run_dir}: no checkpoint.json to resume from") from None
    except (OSError, UnicodeDecodeError) as err:
        raise PathplanError(f"{path}: cannot read ({getattr(err, 'strerror', None) or err})") from None
    return ckpt.parse(text, path)


def checkpoint_episodes(run_dir: Path) -> int | None:
    """The episodes ``run_dir``'s checkpoint counts, or None (no run directory, no or a damaged checkpoint)."""
    try:
        return load_checkpoint(Path(run_dir))[0].episode
    except PathplanError:
        return None


def save_weights(run_dir: Path, state: LearnerState, totals: dict) -> None:
    """``weights.json``: initial and final weights, episodes, wall time [s] and collision
    episodes over every session so far."""
    doc = {
        "initial": list(totals["initial"]),
        "final": state.b.tolist(),
        "episodes": state.episode,
        "wall_seconds": totals["wall_seconds"],
        "collision_episodes": totals["collision_episodes"],
    }
    if state.b.ndim == 2:  # a weight field: "final" is its start cell's, the whole field under "field"
        doc.update(field_weights(run_dir, state, totals))
    write_atomic(run_dir / "weights.json", json.dumps(doc, indent=2))


def load_weights(run_dir: Path) -> dict:
    """``{"initial": [...], "final": [...], "episodes": n, "wall_seconds": s, ...}`` (written from the run's start).

    A process killed between the checkpoint's rename and this file's leaves it one
    checkpoint behind: then the checkpoint's values are returned, the ones a resume continues from.
    """
    path = run_dir / "weights.json"
    try:
        doc = json.loads(path.read_text())
    except FileNotFoundError:
        raise PathplanError(f"{run_dir}: not a run directory (no weights.json)") from None
    except (OSError, ValueError) as err:
        raise PathplanError(f"{path}: unreadable ({err})") from None
    try:
        state, _, totals = load_checkpoint(run_dir)
    except PathplanError:
        return doc  # no checkpoint, or a damaged one: the file is all there is
    if isinstance(doc, dict) and doc.get("episodes") != state.episode:
        doc.update(
            final=state.b.tolist(),
            episodes=state.episode,
            **{k: totals[k] for k in ("wall_seconds", "collision_episodes")},
        )
        if state.b.ndim == 2:
            doc.update(field_weights(run_dir, state, totals))
    return doc


def learned_weights(doc: dict) -> list:
    """The learned weights of :func:`load_weights`' ``doc`` as a run plans with them: ``final``, or a
    field's every cell (every robot's row with per-robot weights), flat as ``pathplan evaluate --from`` takes them."""
    from pathplan_cli.core.field import flat

    return flat(doc["field"]).tolist() if "field" in doc else doc["final"]


def field_weights(run_dir: Path, state: LearnerState, totals: dict) -> dict:
    """A field run's ``final`` (the start cell's weights, or per-robot weights' robot 0's) and
    ``field`` entry of ``weights.json``."""
    from pathplan_cli.core.field import cell_of, field_doc, robot_field_doc
    from pathplan_cli.core.objective import field_cells

    world, exp = load_inputs(run_dir)
    if exp.objective.weight_field.kind == "robot":
        names = [r.name for r in world.team]
        return {"final": state.b[0].tolist(), "field": robot_field_doc(state.b, names, totals["initial"])}
    cells = field_cells(exp)
    c0 = cell_of(*world.start, world.arena.width, world.arena.height, *cells)
    return {"final": state.b[c0].tolist(), "field": field_doc(state.b, cells, totals["initial"])}
