"""A sweep end to end: one ordinary run directory per point of the spec, run on an executor.

    OUT/
      sweep.yaml                    the spec as given
      <world>/<key>=<value>_.../    one run directory per point (plot, replay, evaluate --from work on it)
        before.json                 the policy at the initial weights, scored once the run is done
        after.json                  a team's: its metrics at the learned weights (before.json: at the initial)
      summary.csv, summary.md, fig_*.png   (pathplan_cli.analysis.sweep_report)

A spec with ``planner: orca`` makes every point an ORCA evaluation instead (:mod:`.orca_eval`).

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
from pathplan_cli.baselines.orca import RUN_FILE, require
from pathplan_cli.config import dump
from pathplan_cli.config.sweep import Point, Sweep
from pathplan_cli.core.team import is_team
from pathplan_cli.errors import PathplanError
from pathplan_cli.runs import estimate, executors, orca_eval, rundir, training
from pathplan_cli.runs.estimate import Estimate
from pathplan_cli.runs.executors import Executor
from pathplan_cli.runs.sinks import Report
from pathplan_cli.runs.training import RunSummary, train

BEFORE, AFTER = "before.json", "after.json"
PATH_EVERY = 1000
"""A sweep's runs log a ``/path`` scene every that many episodes (``train``'s default)."""
MAX_PROBES = 8
"""Kinds of run (:func:`_kind`) a sweep's estimate probes, about a second each."""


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
    return (BEFORE, AFTER) if is_team(*rundir.load_inputs(run_dir)) else (BEFORE,)


def _score(run_dir: Path, episodes: int) -> None:
    """``before.json``: the stochastic policy at the run's initial weights (no learning), seeded like the run.
    A team's (``robots:``, or interaction terms): its metrics there and, in ``after.json``, at the learned weights."""
    from pathplan_cli.core.objective import Scene
    from pathplan_cli.learn.evaluate import stochastic
    from pathplan_cli.learn.runner import runner_for

    world, exp = rundir.load_inputs(run_dir)
    if is_team(world, exp):
        return _score_team(run_dir, episodes)
    scene = Scene.build(world, exp)
    b0 = np.asarray(rundir.load_weights(run_dir)["initial"], float)
    ev = stochastic(scene, exp, b0, episodes, exp.learning.seed, runner=runner_for(scene, exp)[0])
    rundir.write_atomic(run_dir / BEFORE, json.dumps(ev, indent=2))


def _score_team(run_dir: Path, episodes: int) -> None:
    """A team's ``before.json`` and ``after.json``: ``{weights, seed, terms, team}``, ``team`` the metrics
    of :func:`~pathplan_cli.learn.team_metrics.team_summary` at the initial and at the learned weights,
    ``episodes`` each, seeded like the run: what ``pathplan evaluate --from RUN --episodes N`` reports."""
    from pathplan_cli.core.team import TeamScene
    from pathplan_cli.learn.runner import runner_for
    from pathplan_cli.learn.team_metrics import team_summary

    world, exp = rundir.load_inputs(run_dir)
    team = TeamScene.build(world, exp)
    runner = runner_for(team, exp)[0]
    wj = rundir.load_weights(run_dir)
    for name, b in ((BEFORE, wj["initial"]), (AFTER, rundir.learned_weights(wj))):
        b = np.asarray(b, float)
        stats = team_summary(team, exp, b, episodes, exp.learning.seed, runner)
        doc = {"weights": b.tolist(), "seed": exp.learning.seed, "terms": list(team.term_names), "team": stats}
        rundir.write_atomic(run_dir / name, json.dumps(doc, indent=2))


def run_job(job: tuple, report: Callable[[int, int], None], stop: Callable[[], bool]) -> dict[str, Any]:
    """One run of a sweep, in whatever process the executor chose; never raises.

    ``job``: (run directory, episodes of ``before.json``, world, experiment, the run's part of
    the sweep's estimate, checked already); the directory is made here, when the run starts,
    unless an earlier sweep made it."""
    run_dir, before_episodes, world, experiment, est = Path(job[0]), *job[1:]
    try:
        if not (run_dir / "checkpoint.json").exists():  # not begun, or its worker died inside create_run
            if stop():  # the sweep was stopped before this run began: leave no directory for it
                return {"status": "interrupted", "episodes": None, "error": ""}
            training.create_run(world, experiment, run_dir)
        progress = Report(lambda c: report(c.state.episode, c.total))
        s = train(run_dir, sinks=[progress], estimated=est, should_stop=stop)
        if s.finished and not all((run_dir / f).exists() for f in _scores(run_dir)):
            _score(run_dir, before_episodes)
        return {"status": "done" if s.finished else "interrupted", "episodes": s.episodes, "error": ""}
    except Exception as err:  # reported in the summary; the other runs go on
        msg = str(err) if isinstance(err, PathplanError) else f"{type(err).__name__}: {err}"
        return {"status": "failed", "episodes": None, "error": msg}


def _same_inputs(run_dir: Path, p: Point) -> bool:
    world, exp = rundir.load_inputs(run_dir)
    return dump(world) == dump(p.world) and dump(exp) == dump(p.experiment)


def _kind(p: Point) -> str:
    """What a probe of ``p`` measures: its world and experiment but for the seed and the episodes."""
    exp = p.experiment.model_dump(mode="json")
    exp["learning"].pop("seed")
    exp["learning"].pop("episodes")
    return json.dumps([p.world_file, exp], sort_keys=True)


def estimate_sweep(sweep: Sweep, dirs: list[Path]) -> list[Estimate]:
    """The episodes still to run in each run of ``sweep``: their log and time, from one probe per
    kind of run (:func:`_kind`, at most :data:`MAX_PROBES`; beyond, the costliest probe's rates).
    An ORCA point has all its episodes or none (:func:`_episodes`)."""
    orca = sweep.spec.planner == "orca"
    probes: dict[str, Estimate] = {}
    parts = []
    for p, d in zip(sweep.points, dirs):
        left = p.experiment.learning.episodes - _episodes(d)
        k = _kind(p)
        if left > 0 and k not in probes and len(probes) < MAX_PROBES:
            probes[k] = (
                orca_eval.probe(p.world, p.experiment) if orca else estimate.new_run(p.world, p.experiment, PATH_EVERY)
            )
        est = probes.get(k) or max(probes.values(), key=lambda e: e.log_bytes / max(e.episodes, 1), default=None)
        parts.append(est.scaled(left) if est is not None else estimate.Estimate(0, 0, 0.0))
    return parts


def prepare(sweep: Sweep, out: Path, workers: int = 1, force: bool = False) -> tuple[list[Path], list[Estimate]]:
    """The run directory of every point, existing ones checked against the spec, and the estimate
    of what is left, checked as ``learn`` checks a run's; then ``out`` and its ``sweep.yaml``.
    A run's own directory is made when the run starts (:func:`run_job`)."""
    dirs = [out / p.name for p in sweep.points]
    orca = sweep.spec.planner == "orca"
    if orca:
        require(f"{sweep.source}: `planner: orca`")
    for d, p in zip(dirs, sweep.points):
        if ((d / "checkpoint.json") if orca else (d / RUN_FILE)).exists():
            what = "a learned run" if orca else "an ORCA evaluation"
            raise PathplanError(
                f"{d}: holds {what}, not one of `planner: {sweep.spec.planner}` ({sweep.source}); use another --out"
            )
        if (d / "experiment.yaml").exists() and not _same_inputs(d, p):
            raise PathplanError(
                f"{d}: holds a run with other inputs than {sweep.source} gives it; use another --out, or delete it"
            )
    parts = estimate_sweep(sweep, dirs)
    disk = next(q for q in [out, *out.parents] if q.exists())
    total = estimate.together([e for e in parts if e.episodes], workers)
    estimate.check(total, disk, force, what=f"the sweep ({len(dirs):,} runs)", lower="the runs or their episodes")
    out.mkdir(parents=True, exist_ok=True)
    if not (out / "sweep.yaml").exists():
        shutil.copyfile(sweep.source, out / "sweep.yaml")
    return dirs, parts


def _done(run_dir: Path, total: int) -> bool:
    orca = orca_eval.finished(run_dir)
    if orca is not None:
        return orca.get("episodes") == total
    try:
        done = rundir.load_checkpoint(run_dir)[0].episode >= total
        return done and all((run_dir / f).exists() for f in _scores(run_dir))
    except PathplanError:
        return False


def _episodes(run_dir: Path) -> int:
    orca = orca_eval.finished(run_dir)
    if orca is not None:
        return int(orca.get("episodes") or 0)
    try:
        return rundir.load_checkpoint(run_dir)[0].episode
    except PathplanError:
        return 0


def run_sweep(
    sweep: Sweep,
    out: Path,
    executor: Executor | None = None,
    *,
    on_progress: Callable[[Progress], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
    plots: bool = True,
    force: bool = False,
    on_estimate: Callable[[Estimate], None] | None = None,
) -> SweepResult:
    """Run (or finish) every point of ``sweep`` under ``out``, then write the summary and figures.

    Nothing is made before the estimate of the whole sweep passed (``force``: run anyway), and
    the runs are not probed again; ``on_estimate`` gets it."""
    out = out.resolve()
    ex = executor if executor is not None else executors.make()
    dirs, parts = prepare(sweep, out, ex.workers or 1, force)
    if on_estimate is not None:
        on_estimate(estimate.together([e for e in parts if e.episodes], ex.workers or 1))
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
        if r.status == "done" and not any((r.run_dir / f).is_file() for f in ("weights.json", RUN_FILE)):
            r.status = "failed"  # the task ran on a node that does not share --out with this one
            r.error = f"{r.run_dir}: not visible on the driver; --out must be storage shared by every node"
        if result.get("episodes") is not None:
            episodes[todo[i]] = result["episodes"]
        tell()

    tell()
    jobs = [
        (str(dirs[k]), sweep.spec.window, sweep.points[k].world, sweep.points[k].experiment, parts[k]) for k in todo
    ]
    try:
        fn = orca_eval.run_job if sweep.spec.planner == "orca" else run_job
        ex.run(fn, jobs, progress, finished, should_stop or (lambda: False))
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
    ex = executors.make("local", 1 if len(run_dirs) <= 1 else workers)
    ex.run(_train_quietly, [str(d) for d in run_dirs], lambda *a: None, lambda i, r, e: results.update({i: r or e}))
    for i in range(len(run_dirs)):
        if isinstance(results.get(i), str):
            raise PathplanError(f"{run_dirs[i]}: {results[i]}")
    return [results[i] for i in range(len(run_dirs))]


def _train_quietly(run_dir: str, report: Callable, stop: Callable) -> RunSummary:
    return train(Path(run_dir))
