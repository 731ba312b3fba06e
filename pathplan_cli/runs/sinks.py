"""The parts a learning run hands every chunk of episodes to, one job each (``runs.training.train``).

A run is a loop over chunks (about 1,000 episodes each); after every chunk each sink's
:meth:`Sink.on_chunk` is called once, in the order the run lists them, never once per
episode. :meth:`Sink.on_start` comes before the first chunk, :meth:`Sink.on_end` after
the last, also when the run failed (``ok`` False); :meth:`Sink.on_message` gets the run's
notes and warnings. A new sink: subclass :class:`Sink`, override what it needs, and pass
it in ``train(run_dir, sinks=[...])``; the run's own sinks (log, field, checkpoints,
health) come first, so a sink passed in sees a chunk that is logged already.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pathplan_cli.config import Experiment, World
from pathplan_cli.core.records import EpisodeBatch
from pathplan_cli.learn.health import Window, health
from pathplan_cli.learn.reinforce import LearnerState
from pathplan_cli.runlog import RunLog
from pathplan_cli.runlog.field import FIELD_EVERY
from pathplan_cli.runs import rundir

WINDOW = 10_000
"""Episodes of the running mean of R (the bar, --live, the summary's last and first means)."""


@dataclass(frozen=True, kw_only=True)
class Start:
    """What a session starts from, for :meth:`Sink.on_start`."""

    run_dir: Path
    world: World
    experiment: Experiment
    state: LearnerState
    total: int
    row: tuple[int | None, str]
    """The row of a weight field the summaries show and its name (``runs.training.reported_row``):
    ``(None, "")`` for global weights."""


@dataclass(frozen=True)
class Chunk:
    """One chunk, for :meth:`Sink.on_chunk`: ``batch`` is a reused buffer (copy what you keep)."""

    batch: EpisodeBatch
    state: LearnerState
    total: int
    mean_R: float
    """Over the last :data:`WINDOW` episodes."""
    rate: float
    """Episodes per second in this session."""


class Sink:
    """One job of a run; every method a no-op unless overridden."""

    def on_start(self, run: Start) -> None:
        pass

    def on_chunk(self, chunk: Chunk) -> None:
        pass

    def on_end(self, state: LearnerState, ok: bool) -> None:
        pass

    def on_message(self, text: str, warning: bool) -> None:
        pass


class Tally:
    """The session's running numbers: mean R over the last :data:`WINDOW`, R of the run's first
    ``first_n`` episodes (none for a resumed session), collision episodes, pace."""

    def __init__(self, episode: int, first_n: int) -> None:
        self.window = Window(WINDOW)
        self.first: list[float] = []
        self.first_n = first_n
        self.collisions = 0
        self.start_episode = episode
        self.t0 = time.perf_counter()

    def add(self, batch: EpisodeBatch) -> None:
        n = batch.n
        self.window.push(batch.R[:n])
        self.collisions += int(batch.collided[:n].any(axis=1).sum())
        if len(self.first) < self.first_n:
            self.first.extend(batch.R[: min(n, self.first_n - len(self.first))].tolist())

    def seconds(self) -> float:
        return time.perf_counter() - self.t0

    def rate(self, episode: int) -> float:
        return (episode - self.start_episode) / max(self.seconds(), 1e-9)


class Sinks:
    """The run's sinks in order (``parts``): ``sinks(batch, state)`` is ``learn.reinforce.run``'s ``on_chunk``."""

    def __init__(self, tally: Tally, total: int) -> None:
        self.parts: list[Sink] = []
        self.tally, self.total = tally, total

    def __call__(self, batch: EpisodeBatch, state: LearnerState) -> None:
        self.tally.add(batch)
        chunk = Chunk(batch, state, self.total, self.tally.window.mean(), self.tally.rate(state.episode))
        for p in self.parts:
            p.on_chunk(chunk)

    def start(self, run: Start) -> None:
        for p in self.parts:
            p.on_start(run)

    def end(self, state: LearnerState, ok: bool) -> None:
        """Every sink's ``on_end``, even after one raised (the first error is raised after all)."""
        error: BaseException | None = None
        for p in self.parts:
            try:
                p.on_end(state, ok)
            except BaseException as err:  # noqa: BLE001 - re-raised below, after the others ended
                error = error or err
        if error is not None:
            raise error

    def say(self, text: str, warning: bool = False) -> None:
        for p in self.parts:
            p.on_message(text, warning)

    def warn(self, text: str) -> None:
        self.say(text, warning=True)


class LogWriter(Sink):
    """Every episode into the MCAP log (``runlog.RunLog``; it encodes on its own thread)."""

    def __init__(self, log: RunLog) -> None:
        self.log = log

    def on_chunk(self, chunk: Chunk) -> None:
        self.log.write(chunk.batch)


class FieldWriter(Sink):
    """A step weight field's every cell into the log's ``/field``: every ``FIELD_EVERY`` episodes, at the
    run's end and at a session's end; nothing for global or per-robot weights."""

    def __init__(self, log: RunLog) -> None:
        self.log = log
        self.on = False
        self.at = -1

    def on_start(self, run: Start) -> None:
        wf = run.experiment.objective.weight_field
        self.on = wf is not None and wf.kind == "step"
        self.at = run.state.episode if run.state.episode > 0 else -1  # a resume: its start is logged already

    def on_chunk(self, chunk: Chunk) -> None:
        st = chunk.state
        if self.on and (st.episode % FIELD_EVERY == 0 or st.episode == chunk.total):
            self.log.write_field(st.episode, st.b)
            self.at = st.episode

    def on_end(self, state: LearnerState, ok: bool) -> None:
        if ok and self.on and self.at != state.episode:
            self.log.write_field(state.episode, state.b)


class Checkpoints(Sink):
    """``checkpoint.json`` and ``weights.json`` every ``every`` episodes and at the end, each counting
    only episodes the log holds already (the log is flushed first): what makes a resume exact."""

    def __init__(self, run_dir: Path, log: RunLog, every: int, inputs: dict, totals: dict, tally: Tally) -> None:
        self.run_dir, self.log, self.every, self.inputs, self.totals, self.tally = (
            run_dir,
            log,
            every,
            inputs,
            totals,
            tally,
        )
        self.logged: tuple[dict, int] = ({}, 0)
        """The state as of the last chunk handed to the log, and its collision episodes."""
        self.last = 0

    @property
    def state(self) -> LearnerState:
        """The state the last checkpoint counts (or will, at the end)."""
        return LearnerState.from_dict(self.logged[0])

    def on_start(self, run: Start) -> None:
        self.logged = (run.state.to_dict(), 0)
        self.last = run.state.episode

    def on_chunk(self, chunk: Chunk) -> None:
        self.logged = (chunk.state.to_dict(), self.tally.collisions)
        if chunk.state.episode - self.last >= self.every:
            self.save()
            self.last = chunk.state.episode

    def on_end(self, state: LearnerState, ok: bool) -> None:
        self.save()  # also after a failure: only after the log holds them (a failed flush keeps the last one)

    def save(self) -> None:
        self.log.flush()  # the log holds every episode the checkpoint counts
        st, collisions = self.logged
        totals = {
            "initial": list(self.totals["initial"]),
            "wall_seconds": self.totals["wall_seconds"] + self.tally.seconds(),
            "collision_episodes": self.totals["collision_episodes"] + collisions,
        }
        rundir.save_checkpoint(self.run_dir, LearnerState.from_dict(st), self.inputs, totals)


class Health(Sink):
    """Warns once of each sign that the run died silently or diverges (``learn.health``)."""

    def __init__(self, initial: list[float], tally: Tally, warn: Callable[[str], None]) -> None:
        self.initial, self.tally, self.warn = initial, tally, warn
        self.found: dict[str, str] = {}
        self.before: np.ndarray | None = None

    def on_start(self, run: Start) -> None:
        self.before = run.state.b.copy()

    def on_chunk(self, chunk: Chunk) -> None:
        for key, msg in health(chunk.state, self.tally.window, self.initial, self.before).items():
            if key not in self.found:
                self.found[key] = msg
                self.warn(msg)
        self.before = chunk.state.b.copy()


class Live(Sink):
    """``--live``: every chunk to a ``runlog.live.LiveServer`` (which throttles by wall time)."""

    def __init__(self, server) -> None:
        self.server = server

    def on_chunk(self, chunk: Chunk) -> None:
        self.server.publish(chunk.batch, chunk.state, chunk.total, chunk.mean_R)


class Report(Sink):
    """``report(chunk)`` after every chunk (a sweep's progress)."""

    def __init__(self, report: Callable[[Chunk], None]) -> None:
        self.report = report

    def on_chunk(self, chunk: Chunk) -> None:
        self.report(chunk)
