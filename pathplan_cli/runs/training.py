"""One learning run end to end: run directory, compiled loop, MCAP log, checkpoints.

:func:`train` is what ``pathplan learn`` calls, and what a sweep calls once per
(seed, hyper-parameter) job, in a process pool here or on a cluster engine
later: it takes plain config objects, writes only into its run directory and
returns a :class:`RunSummary`. Progress and warnings go to callbacks, never to
the terminal.

A resume is refused before anything is written if the checkpoint is damaged
or an input file changed (:mod:`pathplan_cli.runs.checkpoint`); the directory is
locked while a run works in it (:mod:`pathplan_cli.runs.lock`); the log's size and
the time are estimated and checked before the first episode (:mod:`pathplan_cli.runs.estimate`).
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from pathplan_cli import config
from pathplan_cli.config import Experiment, World
from pathplan_cli.core.objective import Scene
from pathplan_cli.core.records import EpisodeBatch
from pathplan_cli.core.team import build_scene
from pathplan_cli.errors import PathplanError
from pathplan_cli.learn.health import diverging
from pathplan_cli.learn.reinforce import LearnerState, run
from pathplan_cli.runs import checkpoint as ckpt
from pathplan_cli.runs import estimate
from pathplan_cli.runs import rundir as runs
from pathplan_cli.runs.lock import run_lock
from pathplan_cli.runs.outputs import DISK_FULL

EPISODES_PER_FILE = 250_000
"""A long run's log is split into files of this many episodes (~60 MB each)."""


class Window:
    """Running mean of the last ``size`` values in a ring buffer (flat memory)."""

    def __init__(self, size: int) -> None:
        self.buf = np.zeros(size)
        self.n = 0

    def push(self, x: np.ndarray) -> None:
        x = x[-len(self.buf) :]
        idx = (self.n + np.arange(len(x))) % len(self.buf)
        self.buf[idx] = x
        self.n += len(x)

    def full(self) -> bool:
        return self.n >= len(self.buf)

    def mean(self) -> float:
        m = min(self.n, len(self.buf))
        return float(self.buf[:m].mean()) if m else float("nan")


@dataclass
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


def start(world: World, experiment: Experiment, out_dir: Path | None = None, root: Path = Path("runs")) -> Path:
    """Make a new run directory holding the resolved inputs and a checkpoint at episode 0."""
    from pathplan_cli.runs import outputs

    if out_dir is None:
        run_dir = runs.new_run_dir(root, world)
    else:
        run_dir = out_dir
        outputs.check_new_run_dir(run_dir)
        outputs.make_run_dir(run_dir)  # a no-op if the caller made it already
    with run_lock(run_dir):
        outputs.check_new_run_dir(run_dir)  # again under the lock: another process may have won
        runs.save_inputs(run_dir, world, experiment)
        # A checkpoint at episode 0, so a run killed before its first periodic one can be resumed.
        state = LearnerState.start(experiment, len(world.team))
        totals = {"initial": list(experiment.objective.initial_weights()), "wall_seconds": 0.0, "collision_episodes": 0}
        runs.save_checkpoint(run_dir, state, ckpt.record(run_dir), totals)
    return run_dir


def health(
    state: LearnerState, window: Window, initial: list[float] | None = None, before: np.ndarray | None = None
) -> dict[str, str]:
    """Signs that a run has died silently or diverges (docs/model.md). ``before``: b at the chunk's start."""
    found = {}
    b = np.atleast_2d(state.b)  # a weight field: every cell's (a team's per-robot weights: every robot's)
    if initial is not None and before is not None:
        msg = diverging(np.broadcast_to(initial, b.shape), np.reshape(before, b.shape), b)
        if msg is not None:
            found["diverging"] = f"{msg} (episode {state.episode:,})"
    if (b[:, 2] < 0).any():
        c = int(np.argmin(b[:, 2]))
        where = f" in weight-field cell {c} ({b.shape[0]} cells)" if state.b.ndim == 2 else ""
        found["b3"] = (
            f"b3 = {b[c, 2]:.4g} < 0{where} at episode {state.episode:,}: D_clsn now attracts the robot into "
            "obstacles, R will drop to 0 and the updates will stop (clip_weights: true prevents it)"
        )
    if window.full() and window.mean() == 0.0:
        found["dead"] = (
            f"R has been 0 for the last {len(window.buf):,} episodes (episode {state.episode:,}): "
            "every update is 0, the run is dead"
        )
    return found


def reported_row(world: World, exp: Experiment) -> tuple[int | None, str]:
    """Which row of a weight field the summaries show (the per-episode record's), and its name:
    ``(None, "")`` for global weights, a step field's start cell, per-robot weights' robot 0."""
    wf = exp.objective.weight_field
    if wf is None:
        return None, ""
    if wf.kind == "robot":
        return 0, f"robot {world.team[0].name}'s row"
    scene = Scene.build(world, exp)
    c = scene.cell(scene.start)
    ix, iy = divmod(c, wf.cells[1])
    return c, f"start cell ({ix}, {iy}) of {wf.cells[0]} x {wf.cells[1]}"


def reported(state: LearnerState, world: World, exp: Experiment) -> list[float]:
    """The weights a summary shows: ``b``, or the row :func:`reported_row` names."""
    if state.b.ndim == 1:
        return state.b.tolist()
    return state.b[reported_row(world, exp)[0]].tolist()


def _disk_error(err: PathplanError, run_dir: Path, files: list[Path]) -> PathplanError:
    """A log writer's failure on a full disk as a plain sentence; anything else unchanged."""
    cause = err.__cause__
    if isinstance(cause, OSError) and cause.errno in DISK_FULL:
        where = files[-1] if files else run_dir
        return PathplanError(f"disk full while writing {where}; the run stopped at its last checkpoint")
    return err


def check_counts(exp: Experiment) -> None:
    """The numbers of a run that only make sense together; checked before anything is created."""
    total, B = exp.learning.episodes, exp.learning.batch
    if total % B:
        raise PathplanError(
            f"--episodes/learning.episodes ({total:,}) must be a multiple of --batch/learning.batch ({B})"
        )


def prepare(run_dir: Path, episodes: int | None) -> tuple[World, Experiment, LearnerState, dict, dict]:
    """Everything a (resumed) run starts from, checked; nothing is written here."""
    from pathplan_cli.runlog import log_files

    world, exp = runs.load_inputs(run_dir)
    state, inputs, totals = runs.load_checkpoint(run_dir)
    ckpt.verify_inputs(run_dir, inputs)
    if episodes is not None:
        exp = config.with_overrides(exp, episodes=episodes)
    check_counts(exp)
    total, B = exp.learning.episodes, exp.learning.batch
    if state.episode > total:
        raise PathplanError(
            f"{run_dir / 'checkpoint.json'}: field 'episode' ({state.episode:,}) is more than the run's "
            f"{total:,} episodes (--episodes must be at least the episodes done)"
        )
    if state.episode % B:
        raise PathplanError(
            f"{run_dir / 'checkpoint.json'}: field 'episode' ({state.episode:,}) is not a multiple of "
            f"batch ({B}) (a damaged checkpoint)"
        )
    if state.episode > 0 and not log_files(run_dir):
        raise PathplanError(
            f"{run_dir}: the checkpoint is at episode {state.episode:,} but there is no log-*.mcap; "
            "a resume would leave the log without those episodes"
        )
    if state.episode < total and log_files(run_dir):
        check_log(run_dir, world, exp, state.episode)
    if state.b.shape != LearnerState.start(exp, len(world.team)).b.shape:
        wf = exp.objective.weight_field
        want = (
            "global weights"
            if wf is None
            else "per-robot weights"
            if wf.kind == "robot"
            else f"a weight field of {wf.cells[0]} x {wf.cells[1]} cells"
        )
        raise PathplanError(
            f"{run_dir / 'checkpoint.json'}: field 'b' holds weights of shape {list(state.b.shape)}, but the run's "
            f"experiment.yaml asks for {want}; a weight field cannot be added to or changed in a started run"
        )
    if totals["collision_episodes"] > state.episode:
        raise PathplanError(f"{run_dir / 'checkpoint.json'}: field 'totals' does not match 'episode'")
    return world, exp, state, inputs, totals


def check_log(run_dir: Path, world: World, exp: Experiment, episodes: int) -> None:
    """Refuse to append to a log that is not this run's or lacks episodes the checkpoint counts.

    Every file that names a world and an experiment must name the run's (``learning.episodes``
    aside, which a resume may change); the log must hold each of episodes ``0 .. episodes - 1``.
    """
    from pathplan_cli.runlog import read_log

    try:
        log = read_log(run_dir, expect=episodes)
    except PathplanError as err:
        if episodes == 0:
            return  # nothing counted yet, nothing to lose: the run starts a new file
        raise PathplanError(
            f"{run_dir}: cannot resume: the checkpoint is at episode {episodes:,} but the log holds none of them ({err})"
        ) from None
    mine = _identity(world.model_dump(mode="json"), exp.model_dump(mode="json"))
    for f, cfg in zip(log.files, log.file_configs):
        if cfg is None:
            continue
        changed = ckpt.diff(mine, _identity(cfg["world"], cfg["experiment"]))
        if changed:
            shown = ", ".join(changed[:3]) + (f" and {len(changed) - 3} more" if len(changed) > 3 else "")
            raise PathplanError(
                f"{f}: a log of another run (it differs from this run's world.yaml and experiment.yaml in {shown}); "
                "a resume appends only to the run's own log: restore its log or start a new run"
            )
    held = int(np.count_nonzero(log.index < episodes))
    if held < episodes:
        raise PathplanError(
            f"{run_dir}: cannot resume: the checkpoint is at episode {episodes:,} but the log holds only {held:,} "
            f"of them ({'; '.join(log.notes)}); a resume would leave the others out of the log for good"
        )


def _identity(world: dict, experiment: dict) -> dict:
    """A run's world and experiment as its log names them, without ``learning.episodes``."""
    if not isinstance(experiment, dict) or not isinstance(experiment.get("learning"), dict):
        return {"world": world, "experiment": experiment}
    learning = {k: v for k, v in experiment["learning"].items() if k != "episodes"}
    return {"world": world, "experiment": {**experiment, "learning": learning}}


def preflight(world: World, experiment: Experiment, path_every: int, disk_dir: Path, force: bool = False):
    """A new run's log size and time (:mod:`pathplan_cli.runs.estimate`), checked before anything is written."""
    from pathplan_cli.learn.runner import runner_for

    scene = build_scene(world, experiment)
    runner, _ = runner_for(scene, experiment)
    state = LearnerState.start(experiment, len(world.team))
    est = estimate.probe(scene, experiment, state, experiment.learning.episodes, runner, path_every)
    estimate.check(est, disk_dir, force)
    return est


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
    *,
    episodes: int | None = None,
    path_every: int = 1000,
    checkpoint_every: int = 50_000,
    force: bool = False,
    estimated: estimate.Estimate | None = None,
    on_progress: Callable[[LearnerState, int, float, float], None] | None = None,
    on_batch: Callable[[EpisodeBatch, LearnerState, int, float], None] | None = None,
    on_warning: Callable[[str], None] | None = None,
    on_note: Callable[[str], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> RunSummary:
    """Learn in ``run_dir`` (made by :func:`start`, or an earlier run to resume) until
    ``episodes`` in all (default: the experiment's), logging every episode.

    ``on_progress(state, total, episodes_per_second, mean_R_last_10k)`` after every chunk;
    ``on_batch(batch, state, total, mean_R_last_10k)`` too, with the chunk's episodes (``--live``);
    ``on_note`` gets where a resume restarts and the run's estimate before it starts.
    A stop request ends the run at the next chunk; everything done is kept. ``force``:
    run even if the log is projected not to fit the disk, or to take over a day;
    ``estimated``: that check was made already (:func:`preflight`, before :func:`start`).
    """
    from pathplan_cli.learn.runner import runner_for
    from pathplan_cli.runlog import RunLog, log_files
    from pathplan_cli.runlog.field import FIELD_EVERY

    def say(msg: str) -> None:
        if on_note is not None:
            on_note(msg)

    world, exp, state, inputs, totals = prepare(run_dir, episodes)
    total = exp.learning.episodes
    resuming = state.episode > 0
    initial = list(totals["initial"])
    done = RunSummary(
        run_dir,
        state.episode,
        total,
        0,
        totals["wall_seconds"],
        initial,
        reported(state, world, exp),
        None,
        float("nan"),
        totals["collision_episodes"],
        resumed_from=state.episode,
        shown=reported_row(world, exp)[1],
    )
    if state.episode == total and resuming:  # finished already: nothing to add to its log
        return done

    scene = build_scene(world, exp)  # a team's TeamScene (docs/model.md section 13)
    runner, note = runner_for(scene, exp)
    if note and on_warning is not None:
        on_warning(note)
    if estimated is None:
        estimated = estimate.probe(scene, exp, state, total, runner, path_every)
        estimate.check(estimated, run_dir, force)
    if resuming:
        say(f"resuming {run_dir} at episode {state.episode:,} of {total:,}")
    say(estimated.text())
    if episodes is not None:  # the one change a resume may make: recorded in the inputs and checkpoint
        runs.save_inputs(run_dir, world, exp)
        inputs = ckpt.record(run_dir)

    window = Window(10_000)
    first: list[float] = []
    first_n = min(10_000, total)
    warned: list[tuple[str, str]] = []
    start_episode = last_ckpt = state.episode
    collisions = 0
    t0 = time.perf_counter()
    # The state as of the last chunk handed to the log: what a checkpoint may count.
    logged = [state.to_dict(), 0]
    before = [state.b.copy()]  # b at the chunk's start, for the divergence check
    field_at = [state.episode if resuming else -1]  # episodes of the last /field message
    on_map = state.b.ndim == 2 and exp.objective.weight_field.kind == "step"  # /field: a step field's cells

    def save(st_dict: dict, coll: int) -> None:
        tot = {
            "initial": initial,
            "wall_seconds": totals["wall_seconds"] + time.perf_counter() - t0,
            "collision_episodes": totals["collision_episodes"] + coll,
        }
        runs.save_checkpoint(run_dir, LearnerState.from_dict(st_dict), inputs, tot)

    # Append to what is there: a resumed run, or one restarted after dying before its
    # first checkpoint (the reader keeps the later copy of an episode logged twice).
    files = {"episodes_per_file": EPISODES_PER_FILE, "append": bool(log_files(run_dir))}
    log = RunLog(run_dir, world, exp, path_every=path_every, **files)
    try:
        with log:

            def on_chunk(batch: EpisodeBatch, st: LearnerState) -> None:
                nonlocal last_ckpt, collisions
                n = batch.n
                log.write(batch)
                window.push(batch.R[:n])
                collisions += int(batch.collided[:n].any(axis=1).sum())
                logged[:] = [st.to_dict(), collisions]
                if not resuming and len(first) < first_n:
                    first.extend(batch.R[: min(n, first_n - len(first))].tolist())
                for key, msg in health(st, window, initial, before[0]).items():
                    if key not in {k for k, _ in warned}:
                        warned.append((key, msg))
                        if on_warning is not None:
                            on_warning(msg)
                before[0] = st.b.copy()
                if on_map and (st.episode % FIELD_EVERY == 0 or st.episode == total):
                    log.write_field(st.episode, st.b)
                    field_at[0] = st.episode
                if st.episode - last_ckpt >= checkpoint_every:
                    log.flush()  # the log holds every episode the checkpoint counts
                    save(*logged)
                    last_ckpt = st.episode
                if on_batch is not None:
                    on_batch(batch, st, total, window.mean())
                if on_progress is not None:
                    rate = (st.episode - start_episode) / max(time.perf_counter() - t0, 1e-9)
                    on_progress(st, total, rate, window.mean())

            try:
                run(scene, exp, state, total, runner=runner, on_chunk=on_chunk, should_stop=should_stop)
                if on_map and field_at[0] != state.episode:  # a session's end: the field as it is
                    log.write_field(state.episode, state.b)
            finally:
                # Only after the log holds them: a failed flush keeps the last checkpoint.
                log.flush()
                save(*logged)
    except PathplanError as err:
        raise _disk_error(err, run_dir, log.files) from None

    ended = LearnerState.from_dict(logged[0])
    wall = time.perf_counter() - t0
    return RunSummary(
        run_dir=run_dir,
        episodes=ended.episode,
        total=total,
        new_episodes=ended.episode - start_episode,
        wall_seconds=totals["wall_seconds"] + wall,
        initial=initial,
        final=reported(ended, world, exp),
        mean_R_first=float(np.mean(first)) if first else None,
        mean_R_last=window.mean(),
        collision_episodes=totals["collision_episodes"] + collisions,
        warnings=[m for _, m in warned],
        shown=done.shown,
        first_n=len(first),
        resumed_from=start_episode,
        session_seconds=wall,
    )
