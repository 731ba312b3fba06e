"""``pathplan evaluate --planner orca``: ORCA on the same world, metrics and log as the paper's planner."""

from __future__ import annotations

import contextlib
from pathlib import Path

from pathplan_cli.cli import render
from pathplan_cli.cli.console import emit_json, flat_columns, out
from pathplan_cli.config import Experiment, World
from pathplan_cli.errors import PathplanError


def evaluate_orca(w: World, e: Experiment, episodes: int, seed: int, out_dir: Path | None, as_json: bool) -> None:
    """ORCA's deterministic path (no perturbation) and ``episodes`` perturbed episodes, each to
    ``out_dir``'s MCAP log if given; the table ``evaluate`` prints for the paper's planner."""
    import numpy as np

    from pathplan_cli.baselines.orca import Orca
    from pathplan_cli.core.team import TeamScene
    from pathplan_cli.learn import evaluate as ev
    from pathplan_cli.learn.team_metrics import describe_team, team_summary

    if out_dir is not None and out_dir.exists() and (not out_dir.is_dir() or any(out_dir.iterdir())):
        raise PathplanError(f"--out {out_dir}: exists and is not an empty directory; ORCA logs into a new one")
    orca = Orca(w, e)  # pyrvo missing: exit 2 before anything is made
    made: list[Path] = []
    if out_dir is not None:
        from pathplan_cli.runs import outputs

        made = outputs.make_run_dir(out_dir)
    try:
        log = _log(out_dir, w, e) if out_dir is not None else contextlib.nullcontext()
    except BaseException:
        from pathplan_cli.runs.outputs import remove_made

        remove_made(made)
        raise
    scene, b = orca.planning, np.array(e.objective.initial_weights())  # b: ignored by ORCA
    det = orca.episode(None)
    with log as sink:
        orca.sink = None if sink is None else sink.write
        if isinstance(scene, TeamScene):
            doc = {"world": w.name, "planner": "orca", "robots": list(scene.names), "episodes": episodes, "seed": seed}
            doc["orca"] = {"weights": None, "deterministic": describe_team(det),
                           "stochastic": team_summary(scene, e, b, episodes, seed, orca)}  # fmt: skip
        else:
            doc = {"world": w.name, "planner": "orca", "temperature": e.policy.temperature, "episodes": episodes}
            sto = ev.stochastic(scene, e, b, episodes, seed, runner=orca)
            doc["orca"] = {
                "weights": None,
                "deterministic": ev.describe(det.robots[0]),
                "stochastic": {**sto, "weights": None},
            }
    if out_dir is not None:
        doc["log"] = str(out_dir)
    _report(w, e, doc, isinstance(scene, TeamScene), as_json)


def _log(out_dir: Path, w: World, e: Experiment):
    from pathplan_cli.runlog import RunLog
    from pathplan_cli.runs.rundir import save_inputs

    save_inputs(out_dir, w, e)
    return RunLog(out_dir, w, e)


def _report(w: World, e: Experiment, doc: dict, team: bool, as_json: bool) -> None:
    if team:
        from pathplan_cli.cli.team import lower_bounds, team_table

        doc["lower_bound"] = lower_bounds(w)
        if as_json:
            emit_json(flat_columns(doc, ["orca"]))
            return
        title = f"evaluate --planner orca: {w.name}, {len(doc['robots'])} robots, {doc['episodes']:,} perturbed episodes, seed {doc['seed']}"
        out.print(team_table(doc, ["orca"], e, title))
    else:
        from pathplan_cli.worldgen.lattice import arrival_bound

        doc["lower_bound"] = arrival_bound(w)
        if as_json:
            emit_json(flat_columns(doc, ["orca"]))
            return
        t = render.evaluate_table(doc, ["orca"])
        t.title = f"evaluate --planner orca: {w.name} ({doc['episodes']:,} perturbed episodes, seed {doc['orca']['stochastic']['seed']})"
        out.print(t)
    if "log" in doc:
        out.print(f"log: {doc['log']}")
