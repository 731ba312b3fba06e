"""One learning run end to end: its directory, the compiled loop, and the sinks every chunk goes to.

:func:`train` is what ``pathplan learn`` calls, and what a sweep calls once per
(seed, hyper-parameter) job in a process pool: it takes a run directory made by
:func:`create_run` (or one to resume), writes only into it and returns a
:class:`RunSummary`. Each job of a run is a sink of :mod:`pathplan_cli.runs.sinks`
(the log, the weight field, checkpoints, the health checks; the caller's progress,
``--live``); notes and warnings go to the sinks, never to the terminal.

A resume is refused before anything is written if the checkpoint is damaged or an
input file changed (:mod:`pathplan_cli.runs.resume`); the directory is locked while a
run works in it (:mod:`pathplan_cli.runs.lock`); the log's size and the time are
estimated and checked before the first episode (:mod:`pathplan_cli.runs.estimate`).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from pathplan_cli.config import Experiment, World, dump
from pathplan_cli.core.objective import Scene
from pathplan_cli.core.team import build_scene
from pathplan_cli.errors import PathplanError
from pathplan_cli.learn.reinforce import ChunkRunner, LearnerState, run
from pathplan_cli.runs import checkpoint as ckpt
from pathplan_cli.runs import estimate, rundir
from pathplan_cli.runs.lock import run_lock
from pathplan_cli.runs.outputs import DISK_FULL
from pathplan_cli.runs.resume import RunStart, reopen
from pathplan_cli.runs.sinks import WINDOW, Checkpoints, FieldWriter, Health, LogWriter, Sink, Sinks, Start, Tally

EPISODES_PER_FILE = 250_000
"""A long run's log is split into files of this many episodes (~60 MB each)."""


@dataclass(frozen=True, kw_only=True)
class TrainOptions:
    """How a run logs and checkpoints; none of it changes what is learned."""

    path_every: int = 1000
    """A ``/path`` scene every that many episodes (0: none)."""
    checkpoint_every: int = 50_000
    force: bool = False
    """Run even if the log is projected not to fit the disk, or to take over a day."""


@dataclass(kw_only=True)
class RunSummary:
    """What a run did. Collisions and wall time: over every session of the run.
    ``mean_R_first``: over its first ``first_n`` episodes (None if resumed)."""

    run_dir: Path
    episodes: int
    total: int
    new_episodes: int
    wall_seconds: float
    initial: list[float]
    final: list[float]
    mean_R_first: float | None
    mean_R_last: float
    collision_episodes: int
    warnings: list[str] = field(default_factory=list)
    shown: str = ""
    """Which row of a weight field ``initial`` and ``final`` are (:func:`reported_row`); "" for global weights."""
    first_n: int = 0
    resumed_from: int = 0
    session_seconds: float = 0.0

    @property
    def finished(self) -> bool:
        return self.episodes >= self.total


@dataclass(frozen=True)
class Built:
    """A run's world made ready once: the scene, the loop that runs it (compiled tables or the
    reference loop, and why), and the checked estimate of its log and time."""

    scene: Any  # a Scene, or a team's TeamScene
    runner: ChunkRunner
    note: str
    estimate: estimate.Estimate


def create_run(world: World, experiment: Experiment, out_dir: Path | None = None, root: Path = Path("runs")) -> Path:
    """Make a new run directory holding the resolved inputs and a checkpoint at episode 0."""
    from pathplan_cli.runs import outputs

    if out_dir is None:
        run_dir = rundir.new_run_dir(root, world)
    else:
        run_dir = out_dir
        if not _cut_short(run_dir, world, experiment):
            outputs.check_new_run_dir(run_dir)
        outputs.make_run_dir(run_dir)  # a no-op if the caller made it already
    with run_lock(run_dir):
        if not _cut_short(run_dir, world, experiment):
            outputs.check_new_run_dir(run_dir)  # again under the lock: another process may have won
        rundir.save_inputs(run_dir, world, experiment)
        # A checkpoint at episode 0, so a run killed before its first periodic one can be resumed.
        state = LearnerState.start(experiment, len(world.team))
        totals = {"initial": list(experiment.objective.initial_weights()), "wall_seconds": 0.0, "collision_episodes": 0}
        rundir.save_checkpoint(run_dir, state, ckpt.record(run_dir), totals)
    return run_dir


def _cut_short(run_dir: Path, world: World, experiment: Experiment) -> bool:
    """Whether ``run_dir`` holds only what :func:`create_run` writes before its checkpoint, for these
    inputs: a process killed in between (a sweep's worker) left it, and writing it again loses nothing."""
    from pathplan_cli.runs import outputs

    found = outputs.run_files(run_dir)
    texts = {"world.yaml": dump(world), "experiment.yaml": dump(experiment)}
    try:
        return bool(found) and all(n in texts and (run_dir / n).read_text(encoding="utf-8") == texts[n] for n in found)
    except OSError:
        return False


def preflight(
    world: World,
    experiment: Experiment,
    path_every: int,
    disk_dir: Path,
    force: bool = False,
    *,
    state: LearnerState | None = None,
    estimated: estimate.Estimate | None = None,
) -> Built:
    """The scene and its loop built, and the log size and time from ``state`` (default: a new run's)
    on checked (:mod:`pathplan_cli.runs.estimate`) unless ``estimated`` was checked already; nothing is written."""
    from pathplan_cli.learn.runner import runner_for

    scene = build_scene(world, experiment)
    runner, note = runner_for(scene, experiment)
    if estimated is None:
        state = state or LearnerState.start(experiment, len(world.team))
        estimated = estimate.probe(scene, experiment, state, experiment.learning.episodes, runner, path_every)
        estimate.check(estimated, disk_dir, force)
    return Built(scene, runner, note or "", estimated)


def reported_row(world: World, exp: Experiment, scene: Scene | None = None) -> tuple[int | None, str]:
    """Which row of a weight field the summaries show (the per-episode record's), and its name:
    ``(None, "")`` for global weights, a step field's start cell, per-robot weights' robot 0."""
    wf = exp.objective.weight_field
    if wf is None:
        return None, ""
    if wf.kind == "robot":
        return 0, f"robot {world.team[0].name}'s row"
    scene = scene or Scene.build(world, exp)
    c = scene.cell(scene.start)
    ix, iy = divmod(c, wf.cells[1])
    return c, f"start cell ({ix}, {iy}) of {wf.cells[0]} x {wf.cells[1]}"


def reported(state: LearnerState, row: int | None) -> list[float]:
    """The weights a summary shows: ``b``, or its row ``row`` (:func:`reported_row`)."""
    return state.b.tolist() if state.b.ndim == 1 else state.b[row].tolist()


def _disk_error(err: PathplanError, run_dir: Path, files: list[Path]) -> PathplanError:
    """A log writer's failure on a full disk as a plain sentence; anything else unchanged."""
    cause = err.__cause__
    if isinstance(cause, OSError) and cause.errno in DISK_FULL:
        where = files[-1] if files else run_dir
        return PathplanError(f"disk full while writing {where}; the run stopped at its last checkpoint")
    return err


def _locked(fn: Callable) -> Callable:
    """``fn(run_dir, ...)`` holding the run directory's lock (:mod:`pathplan_cli.runs.lock`) throughout."""

    @functools.wraps(fn)
    def locked(run_dir: Path, *args: Any, **kwargs: Any) -> Any:
        with run_lock(run_dir):
            return fn(run_dir, *args, **kwargs)

    return locked


@_locked
def train(
    run_dir: Path,
    options: TrainOptions = TrainOptions(),
    sinks: Sequence[Sink] = (),
    *,
    begin: RunStart | None = None,
    built: Built | None = None,
    estimated: estimate.Estimate | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> RunSummary:
    """Learn in ``run_dir`` until the experiment's episodes, every chunk handed to the run's sinks, then ``sinks``.

    ``begin``: the run as :func:`pathplan_cli.runs.resume.reopen` read it (with a resume's ``--episodes``);
    ``built``: its scene and checked estimate from :func:`preflight`; ``estimated``: only the estimate,
    checked already (a sweep's). A stop request ends the run at the next chunk; everything done is kept.
    """
    from pathplan_cli.runlog import RunLog, log_files

    begin = begin or reopen(run_dir)
    world, exp, state, total = begin.world, begin.experiment, begin.state, begin.total
    if begin.finished:  # nothing to add to its log
        return _summary(begin, state, reported_row(world, exp))
    built = built or preflight(world, exp, options.path_every, run_dir, options.force, state=state, estimated=estimated)
    row = reported_row(world, exp, built.scene)
    inputs = begin.inputs
    if begin.changed:  # the one change a resume may make (--episodes): recorded in the inputs and checkpoint
        rundir.save_inputs(run_dir, world, exp)
        inputs = ckpt.record(run_dir)
    tally = Tally(state.episode, first_n=0 if begin.resumed else min(WINDOW, total))
    # Append to what is there: a resumed run, or one restarted after dying before its
    # first checkpoint (the reader keeps the later copy of an episode logged twice).
    files = {"episodes_per_file": EPISODES_PER_FILE, "append": bool(log_files(run_dir))}
    log = RunLog(run_dir, world, exp, path_every=options.path_every, **files)
    checkpoints = Checkpoints(run_dir, log, options.checkpoint_every, inputs, begin.totals, tally)
    out = Sinks(tally, total)
    health = Health(begin.totals["initial"], tally, out.warn)
    out.parts = [LogWriter(log), FieldWriter(log), checkpoints, health, *sinks]  # the run's own first
    if built.note:
        out.warn(built.note)
    if begin.resumed:
        out.say(f"resuming {run_dir} at episode {state.episode:,} of {total:,}")
    out.say(built.estimate.text())
    try:
        with log:
            out.start(Start(run_dir=run_dir, world=world, experiment=exp, state=state, total=total, row=row))
            ok = False
            try:
                run(built.scene, exp, state, total, runner=built.runner, on_chunk=out, should_stop=should_stop)
                ok = True
            finally:
                out.end(state, ok)
    except PathplanError as err:
        raise _disk_error(err, run_dir, log.files) from None
    return _summary(begin, checkpoints.state, row, tally, list(health.found.values()))


def _summary(
    begin: RunStart, ended: LearnerState, row: tuple, tally: Tally | None = None, warnings: Sequence[str] = ()
) -> RunSummary:
    """What a session did: from ``begin`` to ``ended``, counted in ``tally`` (None: it ran nothing)."""
    start = tally.start_episode if tally is not None else ended.episode
    first, seconds = (tally.first, tally.seconds()) if tally is not None else ([], 0.0)
    return RunSummary(
        run_dir=begin.run_dir,
        episodes=ended.episode,
        total=begin.total,
        new_episodes=ended.episode - start,
        wall_seconds=begin.totals["wall_seconds"] + seconds,
        initial=list(begin.totals["initial"]),
        final=reported(ended, row[0]),
        mean_R_first=float(np.mean(first)) if first else None,
        mean_R_last=tally.window.mean() if tally is not None else float("nan"),
        collision_episodes=begin.totals["collision_episodes"] + (tally.collisions if tally is not None else 0),
        warnings=list(warnings),
        shown=row[1],
        first_n=len(first),
        resumed_from=start,
        session_seconds=seconds,
    )
