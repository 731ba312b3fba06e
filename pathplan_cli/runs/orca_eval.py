"""A sweep's point under ``planner: orca``: ``pathplan evaluate WORLD --planner orca`` into a run directory.

    <run>/world.yaml, experiment.yaml   the inputs (``learning.episodes``: the ORCA episodes, ``learning.seed``: their seed)
    <run>/log-*.mcap                    every episode, as ``evaluate --planner orca --out`` logs it
    <run>/before.json, after.json       a team's: the same ``{planner, weights: null, seed, terms, team}`` in both
                                        (ORCA learns nothing); one robot's: ``before.json``, evaluate's ``stochastic``
    <run>/orca.json                     written last: ``{planner, episodes, seed, wall_seconds}``

An evaluation that did not finish (no ``orca.json``) is made again from its first episode.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import zstandard

from pathplan_cli.baselines.orca import RUN_FILE, Orca
from pathplan_cli.config import Experiment, World
from pathplan_cli.core.team import TeamScene
from pathplan_cli.errors import PathplanError
from pathplan_cli.runs import estimate, rundir
from pathplan_cli.runs.estimate import Estimate

BEFORE, AFTER = "before.json", "after.json"
PROBE_EPISODES = 3
"""ORCA episodes an estimate times (a tenth of a second or less each)."""


class _Stopped(Exception):
    """The driver asked the sweep to stop."""


def finished(run_dir: Path) -> dict | None:
    """The ``orca.json`` of a finished ORCA evaluation in ``run_dir``, None if there is none."""
    try:
        return json.loads((run_dir / RUN_FILE).read_text())
    except (OSError, ValueError):
        return None


def _weights(exp: Experiment) -> np.ndarray:
    """What the frozen runs take for weights: ignored by ORCA (as ``evaluate --planner orca``)."""
    return np.array(exp.objective.initial_weights())


def evaluate(run_dir: Path, world: World, exp: Experiment, report: Callable[[int, int], None], stop) -> dict:
    """``exp.learning.episodes`` ORCA episodes seeded ``exp.learning.seed`` into ``run_dir``; its ``orca.json``."""
    from pathplan_cli.learn.evaluate import stochastic
    from pathplan_cli.learn.team_metrics import team_summary
    from pathplan_cli.runlog import RunLog

    orca = Orca(world, exp)  # pyrvo missing: the error, nothing made
    for f in [*run_dir.glob("log-*.mcap"), run_dir / BEFORE, run_dir / AFTER]:  # a half-done evaluation's
        f.unlink(missing_ok=True)
    run_dir.mkdir(parents=True, exist_ok=True)
    rundir.save_inputs(run_dir, world, exp)
    n, seed = exp.learning.episodes, exp.learning.seed

    def watched(scene, experiment, state, uniforms, out) -> None:
        orca(scene, experiment, state, uniforms, out)
        report(state.episode, n)
        if stop():
            raise _Stopped

    t0 = time.perf_counter()
    with RunLog(run_dir, world, exp) as log:
        orca.sink = log.write
        scene = orca.planning
        if isinstance(scene, TeamScene):
            stats = team_summary(scene, exp, _weights(exp), n, seed, watched)
            doc: dict[str, Any] = {"planner": "orca", "weights": None, "seed": seed, "terms": list(scene.term_names)}
            docs = {BEFORE: {**doc, "team": stats}, AFTER: {**doc, "team": stats}}
        else:
            docs = {BEFORE: {**stochastic(scene, exp, _weights(exp), n, seed, runner=watched), "weights": None}}
    for name, d in docs.items():
        rundir.write_atomic(run_dir / name, json.dumps(d, indent=2))
    done = {"planner": "orca", "episodes": n, "seed": seed, "wall_seconds": time.perf_counter() - t0}
    rundir.write_atomic(run_dir / RUN_FILE, json.dumps(done, indent=2))
    return done


def run_job(job: tuple, report: Callable[[int, int], None], stop: Callable[[], bool]) -> dict[str, Any]:
    """``runs.sweep.run_job`` for an ORCA point (the same ``job``); never raises."""
    run_dir, _window, world, experiment, _est = Path(job[0]), *job[1:]
    try:
        done = finished(run_dir)
        if done is None or done.get("episodes") != experiment.learning.episodes:
            if stop():  # stopped before this point began
                return {"status": "interrupted", "episodes": None, "error": ""}
            done = evaluate(run_dir, world, experiment, report, stop)
        return {"status": "done", "episodes": done["episodes"], "error": ""}
    except _Stopped:
        return {"status": "interrupted", "episodes": 0, "error": ""}
    except Exception as err:  # reported in the summary; the other points go on
        msg = str(err) if isinstance(err, PathplanError) else f"{type(err).__name__}: {err}"
        return {"status": "failed", "episodes": None, "error": msg}


def probe(world: World, exp: Experiment) -> Estimate:
    """The whole of an ORCA point, from :data:`PROBE_EPISODES` episodes timed and encoded as the log would."""
    from pathplan_cli.learn.evaluate import run_frozen

    orca = Orca(world, exp)
    batches = []
    t0 = time.perf_counter()
    run_frozen(orca.planning, exp, _weights(exp), PROBE_EPISODES, 0, orca, lambda b, _s: batches.append(b.copy()))
    seconds = time.perf_counter() - t0
    cz = zstandard.ZstdCompressor()
    packed = sum(len(cz.compress(b"".join(estimate._messages(orca.planning, b)))) for b in batches)
    per_episode = packed / PROBE_EPISODES + estimate.MESSAGE_BYTES
    base = Estimate(PROBE_EPISODES, int(per_episode * PROBE_EPISODES) + estimate.FILE_BYTES, seconds, PROBE_EPISODES)
    return base.scaled(exp.learning.episodes)
