"""What a run in its directory starts from, new or resumed, every part checked; nothing is written here.

:func:`reopen` reads the resolved inputs and the checkpoint, verifies the inputs' hashes
(:mod:`pathplan_cli.runs.checkpoint`) and that the log holds every episode the checkpoint
counts; ``--episodes`` of a resume is laid over the experiment here, so a new run and a
resume reach ``runs.training.train`` the same way: the episode count inside the experiment.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pathplan_cli import config
from pathplan_cli.config import Experiment, World
from pathplan_cli.errors import PathplanError
from pathplan_cli.learn.reinforce import LearnerState
from pathplan_cli.runs import checkpoint as ckpt
from pathplan_cli.runs import rundir


@dataclass(frozen=True, kw_only=True)
class RunStart:
    """A run's inputs and checkpoint as a session starts from them."""

    run_dir: Path
    world: World
    experiment: Experiment
    """With ``--episodes`` laid over it (a resume may change only that)."""
    state: LearnerState
    """Where the session starts; the loop advances this very object."""
    inputs: dict
    """The inputs' hashes the checkpoint records (:func:`pathplan_cli.runs.checkpoint.record`)."""
    totals: dict
    """``initial``, ``wall_seconds`` and ``collision_episodes`` over every session so far."""
    changed: bool = False
    """``--episodes`` differs from the run's: to be recorded in its inputs and checkpoint."""

    @property
    def resumed(self) -> bool:
        return self.state.episode > 0

    @property
    def total(self) -> int:
        return self.experiment.learning.episodes

    @property
    def finished(self) -> bool:
        return self.resumed and self.state.episode == self.total


def check_counts(exp: Experiment) -> None:
    """The numbers of a run that only make sense together; checked before anything is created."""
    total, B = exp.learning.episodes, exp.learning.batch
    if total % B:
        raise PathplanError(
            f"--episodes/learning.episodes ({total:,}) must be a multiple of --batch/learning.batch ({B})"
        )


def reopen(run_dir: Path, episodes: int | None = None) -> RunStart:
    """The run in ``run_dir`` (made by ``runs.training.create_run``, or one to resume), with
    ``episodes`` in all if given; refused with a message naming the file and field if it cannot go on."""
    from pathplan_cli.runlog import log_files

    world, saved = rundir.load_inputs(run_dir)
    state, inputs, totals = rundir.load_checkpoint(run_dir)
    ckpt.verify_inputs(run_dir, inputs)
    exp = saved if episodes is None else config.with_overrides(saved, episodes=episodes)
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
    return RunStart(
        run_dir=run_dir, world=world, experiment=exp, state=state, inputs=inputs, totals=totals, changed=exp != saved
    )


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
