"""A sweep end to end: one ordinary run directory per point of the spec, run on an executor.

    OUT/
      sweep.yaml                    the spec as given
      <world>/<key>=<value>_.../    one run directory per point (plot, replay, evaluate --from work on it)
        before.json                 the policy at the initial weights, scored once the run is done
        after.json                  a team's: its metrics at the learned weights (before.json: at the initial)
      summary.csv, summary.md, fig_*.png   (pathplan_cli.analysis.sweep_report)

Running the same sweep again skips finished runs and resumes the others
(``training.train`` continues from a run's checkpoint). A run that fails is
reported with its error and the others go on. Nothing is printed: progress
goes to a callback, the CLI draws it.
"""

from __future__ import annotations

import json
import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from pathplan_cli.analysis import sweep_report
from pathplan_cli.config import dump
from pathplan_cli.config.sweep import Point, Sweep
from pathplan_cli.core.team import is_team
from pathplan_cli.errors import PathplanError
from pathplan_cli.runs import rundir as runs
from pathplan_cli.runs import training
from pathplan_cli.runs.executors import InProcess, LocalPool
from pathplan_cli.runs.training import RunSummary, train

BEFORE, AFTER = "before.json", "after.json"


@dataclass
class Progress:
    """The whole sweep so far: runs finished, episodes done, episodes per second over all workers."""

    runs_done: int
    runs_total: int
    episodes: int
    episodes_total: int
    rate: float
    failed: int = 0


@dataclass
class SweepResult:
    out: Path
    runs: list[sweep_report.RunRecord]
    files: list[Path] = field(default_factory=list)

    @property
    def failed(self) -> list[sweep_report.RunRecord]:
        return [r for r in self.runs if r.status == "failed"]

    @property
    def interrupted(self) -> bool:
        return any(r.status == "interrupted" for r in self.runs)


def _scores(run_dir: Path) -> tuple[str, ...]:
    """The files a finished run of a sweep holds beside its run: ``before.json``, a team's ``after.json`` too."""
    return (BEFORE, AFTER) if is_team(*runs.load_inputs(run_dir)) else (BEFORE,)


def _score(run_dir: Path, episodes: int) -> None:
    """``before.json``: the stochastic policy at the run's initial weights (no learning), seeded like the run.
    A team's (``robots:``, or interaction terms): its metrics there and, in ``after.json``, at the learned weights."""
    from pathplan_cli.core.objective import Scene
    from pathplan_cli.learn.evaluate import stochastic
    from pathplan_cli.learn.runner import runner_for

    world, exp = runs.load_inputs(run_dir)
    if is_team(world, exp):
        return _score_team(run_dir, episodes)
    scene = Scene.build(world, exp)
    b0 = np.asarray(runs.load_weights(run_dir)["initial"], float)
    ev = stochastic(scene, exp, b0, episodes, exp.learning.seed, runner=runner_for(scene, exp)[0])
    runs.write_atomic(run_dir / BEFORE, json.dumps(ev, indent=2))


def _score_team(run_dir: Path, episodes: int) -> None:
    """A team's ``before.json`` and ``after.json``: ``{weights, seed, terms, team}``, ``team`` the metrics
    of :func:`~pathplan_cli.learn.team_metrics.team_stats` at the initial and at the learned weights,
    ``episodes`` each, seeded like the run: what ``pathplan evaluate --from RUN --episodes N`` reports."""
    from pathplan_cli.core.team import TeamScene
    from pathplan_cli.learn.runner import runner_for
    from pathplan_cli.learn.team_metrics import team_episodes, team_stats

    world, exp = runs.load_inputs(run_dir)
    team = TeamScene.build(world, exp)
    runner = runner_for(team, exp)[0]
    wj = runs.load_weights(run_dir)
    for name, b in ((BEFORE, wj["initial"]), (AFTER, runs.learned_weights(wj))):
        b = np.asarray(b, float)
        stats = team_stats(team_episodes(team, exp, b, episodes, exp.learning.seed, runner))
        doc = {"weights": b.tolist(), "seed": exp.learning.seed, "terms": list(team.term_names), "team": stats}
        runs.write_atomic(run_dir / name, json.dumps(doc, indent=2))


def run_job(job: tuple[str, int], report: Callable[[int, int], None], stop: Callable[[], bool]) -> dict[str, Any]:
    """One run of a sweep, in whatever process the executor chose; never raises."""
    run_dir, before_episodes = Path(job[0]), job[1]
    try:
        s = train(run_dir, on_progress=lambda st, total, rate, rbar: report(st.episode, total), should_stop=stop)
        if s.finished and not all((run_dir / f).exists() for f in _scores(run_dir)):
            _score(run_dir, before_episodes)
        return {"status": "done" if s.finished else "interrupted", "episodes": s.episodes, "error": ""}
    except Exception as err:  # reported in the summary; the other runs go on
        msg = str(err) if isinstance(err, PathplanError) else f"{type(err).__name__}: {err}"
        return {"status": "failed", "episodes": None, "error": msg}


def _same_inputs(run_dir: Path, p: Point) -> bool:
    world, exp = runs.load_inputs(run_dir)
    return dump(world) == dump(p.world) and dump(exp) == dump(p.experiment)


def prepare(sweep: Sweep, out: Path) -> list[Path]:
    """The run directory of every point: existing ones checked against the spec, then new ones made."""
    dirs = [out / p.name for p in sweep.points]
    for d, p in zip(dirs, sweep.points):
        if (d / "experiment.yaml").exists() and not _same_inputs(d, p):
            raise PathplanError(
                f"{d}: holds a run with other inputs than {sweep.source} gives it; use another --out, or delete it"
            )
    out.mkdir(parents=True, exist_ok=True)
    if not (out / "sweep.yaml").exists():
        shutil.copyfile(sweep.source, out / "sweep.yaml")
    for d, p in zip(dirs, sweep.points):
        if not (d / "experiment.yaml").exists():
            training.start(p.world, p.experiment, d)
    return dirs


def _done(run_dir: Path, total: int) -> bool:
    try:
        done = runs.load_checkpoint(run_dir)[0].episode >= total
        return done and all((run_dir / f).exists() for f in _scores(run_dir))
    except PathplanError:
        return False


def _episodes(run_dir: Path) -> int:
    try:
        return runs.load_checkpoint(run_dir)[0].episode
    except PathplanError:
        return 0


def run_sweep(
    sweep: Sweep,
    out: Path,
    executor: Any = None,
    *,
    on_progress: Callable[[Progress], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
    plots: bool = True,
) -> SweepResult:
    """Run (or finish) every point of ``sweep`` under ``out``, then write the summary and figures."""
    out = out.resolve()
    dirs = prepare(sweep, out)
    totals = [p.experiment.learning.episodes for p in sweep.points]
    records = [
        sweep_report.RunRecord(p.name, Path(p.world_file).stem, p.params, d, "pending")
        for p, d in zip(sweep.points, dirs)
    ]
    todo = []
    for k, (d, total) in enumerate(zip(dirs, totals)):
        if _done(d, total):
            records[k].status = "done"
        else:
            todo.append(k)
    episodes = [_episodes(d) for d in dirs]
    start_eps, t0 = sum(episodes), time.perf_counter()

    def tell() -> None:
        if on_progress is not None:
            done = sum(r.status in ("done", "failed") for r in records)
            rate = (sum(episodes) - start_eps) / max(time.perf_counter() - t0, 1e-9)
            failed = sum(r.status == "failed" for r in records)
            on_progress(Progress(done, len(records), sum(episodes), sum(totals), rate, failed))

    def progress(i: int, ep: int, total: int) -> None:
        episodes[todo[i]] = ep
        tell()

    def finished(i: int, result: dict | None, error: str | None) -> None:
        r = records[todo[i]]
        result = result or {"status": "failed", "error": error or "the job returned nothing"}
        r.status, r.error = result["status"], result.get("error", "")
        if r.status == "done" and not (r.run_dir / "weights.json").is_file():
            r.status = "failed"  # the task ran on a node that does not share --out with this one
            r.error = f"{r.run_dir}: not visible on the driver; --out must be storage shared by every node"
        if result.get("episodes") is not None:
            episodes[todo[i]] = result["episodes"]
        tell()

    tell()
    ex = executor if executor is not None else LocalPool()
    jobs = [(str(dirs[k]), sweep.spec.window) for k in todo]
    try:
        ex.run(run_job, jobs, progress, finished, should_stop or (lambda: False))
    finally:
        for r in records:
            if r.status == "pending":
                r.status = "interrupted"
        res = SweepResult(out, records)
        res.files = sweep_report.write(out, sweep.keys, records, sweep.spec.window, plots=plots)
    return res


def run_jobs(run_dirs: list[Path], workers: int | None = None) -> list[RunSummary]:
    """Run prepared run directories to their end, at most ``workers`` at a time (``runs.reproduce``)."""
    results: dict[int, Any] = {}
    ex = InProcess() if workers == 1 or len(run_dirs) <= 1 else LocalPool(workers)
    ex.run(_train_quietly, [str(d) for d in run_dirs], lambda *a: None, lambda i, r, e: results.update({i: r or e}))
    for i in range(len(run_dirs)):
        if isinstance(results.get(i), str):
            raise PathplanError(f"{run_dirs[i]}: {results[i]}")
    return [results[i] for i in range(len(run_dirs))]


def _train_quietly(run_dir: str, report: Callable, stop: Callable) -> RunSummary:
    return train(Path(run_dir))
