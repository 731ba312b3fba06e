"""The paper's experiment (Sect. 4) for several seeds.

:func:`reproduce` makes (or continues) one run per seed under ``out/``, runs
them on a process pool, reads their logs and summarises each as a
:class:`~pathplan_cli.analysis.report.SeedResult`; the paper's findings are judged
by :mod:`pathplan_cli.analysis.findings` and the table is
:func:`pathplan_cli.analysis.report.table`. Nothing is printed.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pathplan_cli.analysis import findings
from pathplan_cli.analysis.report import SeedResult
from pathplan_cli.config import Experiment, World
from pathplan_cli.core.objective import Scene
from pathplan_cli.learn.evaluate import describe, deterministic, stochastic
from pathplan_cli.runs import rundir as runs
from pathplan_cli.runs import training
from pathplan_cli.runs.sweep import run_jobs


def prepare(
    world: World, experiment: Experiment, seeds: list[int], out: Path, episodes: int | None = None
) -> list[Path]:
    """One run directory per seed under ``out`` (kept if it already exists: resumed or skipped)."""
    dirs = []
    for s in seeds:
        d = out / f"seed-{s}"
        if not (d / "experiment.yaml").exists():
            learning = {"seed": s} if episodes is None else {"seed": s, "episodes": episodes}
            exp = experiment.model_copy(update={"learning": experiment.learning.model_copy(update=learning)})
            training.create_run(world, exp, d)
        dirs.append(d)
    return dirs


def summarise(run_dir: Path, window: int, before_episodes: int = 10_000) -> SeedResult:
    """Score one finished run from its log and its inputs; the policy at the
    initial weights is evaluated afresh over ``before_episodes`` (no learning)."""
    from pathplan_cli.learn.runner import runner_for
    from pathplan_cli.runlog import read_log

    world, exp = runs.load_inputs(run_dir)
    log = read_log(run_dir)
    win = findings.windows(log.R, log.R_time, log.R_dist, window)
    weights = runs.load_weights(run_dir)
    scene = Scene.build(world, exp)
    b0 = np.asarray(weights["initial"], float)
    ev = stochastic(scene, exp, b0, before_episodes, exp.learning.seed, runner=runner_for(scene, exp)[0])
    return SeedResult(
        seed=exp.learning.seed,
        run_dir=run_dir,
        episodes=int(len(log.R)),
        window=win["window"],
        wall_seconds=weights.get("wall_seconds"),
        initial=weights["initial"],
        final=weights["final"],
        before={k: ev[k]["mean"] for k in ("R", "R_time", "R_dist")},
        first=win["first"],
        last=win["last"],
        b3=findings.b3_course(b0[2], log.b_after),
        curve=findings.curve(log.R, log.R_time, log.R_dist, log.b_after, b0[2], window),
        det_before=describe(deterministic(scene, exp, np.asarray(weights["initial"], float))),
        det_after=describe(deterministic(scene, exp, np.asarray(weights["final"], float))),
    )


def reproduce(
    world: World,
    experiment: Experiment,
    seeds: list[int],
    out: Path,
    *,
    episodes: int | None = None,
    window: int = 10_000,
    workers: int | None = None,
) -> list[SeedResult]:
    """Run (or finish) every seed, then score each run."""
    dirs = prepare(world, experiment, seeds, out, episodes)
    run_jobs(dirs, workers)
    return [summarise(d, window) for d in dirs]
