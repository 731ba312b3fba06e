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
from pathplan_cli.runs import rundir, training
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

    world, exp = rundir.load_inputs(run_dir)
    log = read_log(run_dir)
    win = findings.windows(log.R, log.R_time, log.R_dist, window)
    weights = rundir.load_weights(run_dir)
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


DOC_FILES = (
    "fig3_reward.png",
    "fig3b_reward_early.png",
    "fig4_weights.png",
    "fig5_path_initial.png",
    "fig6_path_learned.png",
    "reproduction.md",
)
"""What :func:`write_docs` writes into its folder."""


def write_docs(
    results: list[SeedResult], window: int, docs: Path, readme: Path | None, command: str, workers: int
) -> str:
    """Figs. 3-6 (Fig. 3 with the band over seeds) into ``docs``, the table into ``docs/reproduction.md``
    and between the reproduce markers of ``readme``; -> the table."""
    from pathplan_cli.analysis import plots, report
    from pathplan_cli.runlog import read_log

    docs.mkdir(parents=True, exist_ok=True)
    logs = [read_log(r.run_dir) for r in results]
    n = results[0].episodes
    before = float(np.mean([r.before["R"] for r in results]))
    marks = [
        (0, before, f"this project: R at b = (1,1,1), before learning ({before:.2f})"),
        (0, findings.PAPER["R_before"], "paper: R before learning (4.35)"),
        (n, findings.PAPER["R_after"], "paper: R at the end (8.17)"),
    ]
    plots.plot_rewards(logs, docs / "fig3_reward.png", window, marks=marks)
    early = max(n // 50, 10)
    plots.plot_rewards(logs, docs / "fig3b_reward_early.png", max(early // 40, 1), episodes=early, marks=marks[:2])
    plots.plot_weights(logs, docs / "fig4_weights.png")
    first = results[0]
    plots.plot_paths(logs[0], docs, first.initial, first.final, note=f"seed {first.seed}")
    where = report.machine()
    text = report.table(results, machine=where, workers=workers)
    (docs / "reproduction.md").write_text(
        "# Reproduction of the paper's Sect. 4\n\n"
        f"Made by `{command}` ({n:,} episodes per seed, windows of {window:,}) on {where}.\n\n" + text
    )
    if readme is not None:
        new, found = report.replace_block(readme.read_text(), "reproduce", text)
        if found:
            readme.write_text(new)
    return text
