"""Before a run: how big its log will be and how long it will take, from a short probe.

The probe runs up to :data:`PROBE_EPISODES` episodes (at most about
:data:`PROBE_SECONDS`) on a copy of the learner's state, so the run itself is
untouched, and encodes and compresses them as the log writer would (a team's
episodes with every robot's path). An episode's bytes grow linearly with its
steps; learning shortens episodes (fig1: a mean of 30 steps over the first
1,000 episodes, 22 after 20,000), so the size is projected at the probe's
lower-quartile length (:data:`TYPICAL_QUANTILE`), which predicts a whole run's
mean better than the probe's mean (docs/limits.md, "Estimates"). The time is
the probe's median learning time per step plus its encoding time per step, at
the machine's present load, times the steps projected.
"""

from __future__ import annotations

import copy
import math
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import zstandard

from pathplan_cli.config import Experiment, World
from pathplan_cli.core.objective import Scene
from pathplan_cli.core.records import EpisodeBatch
from pathplan_cli.core.team import TeamScene
from pathplan_cli.errors import PathplanError
from pathplan_cli.learn.reinforce import ChunkRunner, LearnerState, run

PROBE_EPISODES = 1000
PROBE_SECONDS = 2.0
MAX_HOURS = 24.0
"""A run projected to take longer than this needs ``--force``."""
PATH_BYTES = 64
"""Bytes of a ``/path`` scene per step of one robot's path (protobuf, uncompressed; an upper bound)."""
TYPICAL_QUANTILE = 0.25
"""The probe's episode length a whole run is projected at: learning shortens episodes, so the
first episodes' mean overstates a run's (docs/limits.md, "Estimates")."""
MESSAGE_BYTES = 16
"""Bytes of an MCAP message index entry per episode (outside the compressed chunks)."""
FILE_BYTES = 16_000
"""Bytes of a log file without episodes: schemas, metadata, the world, the summary (measured: 12.6 kB)."""
EPISODES_PER_FILE = 250_000
"""As ``runs.training.EPISODES_PER_FILE``: a new log file (and its fixed bytes) that often."""


@dataclass
class Estimate:
    episodes: int  # still to run
    log_bytes: int  # projected [bytes]
    seconds: float  # projected [s]
    probed: int = 0  # episodes the probe ran, the basis of both

    def scaled(self, episodes: int) -> Estimate:
        """The same kind of run for ``episodes`` episodes (bytes and time per episode kept)."""
        if self.episodes <= 0 or episodes <= 0:
            return Estimate(max(episodes, 0), 0, 0.0, self.probed)
        files = math.ceil(self.episodes / EPISODES_PER_FILE) * FILE_BYTES
        per = (self.log_bytes - files) / self.episodes
        log = per * episodes + math.ceil(episodes / EPISODES_PER_FILE) * FILE_BYTES
        return Estimate(episodes, int(log), self.seconds / self.episodes * episodes, self.probed)

    def text(self) -> str:
        basis = f" (from a probe of {self.probed:,} episodes at this machine's present load)" if self.probed else ""
        return (
            f"{self.episodes:,} episodes: about {human_bytes(self.log_bytes)} of log, "
            f"about {human_time(self.seconds)}{basis}"
        )


def human_bytes(n: float) -> str:
    for unit in ("bytes", "kB", "MB", "GB", "TB"):
        if n < 1000 or unit == "TB":
            return f"{n:.0f} {unit}" if unit == "bytes" else f"{n:.3g} {unit}"
        n /= 1000
    raise AssertionError


def human_time(s: float) -> str:
    if s < 120:
        return f"{s:.0f} s" if s >= 1 else "1 s"
    if s < 7200:
        return f"{s / 60:.0f} min"
    return f"{s / 3600:,.1f} hours"


def _messages(scene: Scene, batch: EpisodeBatch) -> list[bytes]:
    """The ``/episode`` messages the log writer makes of ``batch``."""
    from pathplan_cli.runlog.schema import encode_batch

    if isinstance(scene, TeamScene):
        return encode_batch(batch, list(scene.term_names), list(scene.names))
    return encode_batch(batch)


def _field_bytes(experiment: Experiment, b: np.ndarray) -> int:
    """Bytes of one ``/field`` and ``/field_scene`` pair of a weight-field run (0 otherwise; uncompressed)."""
    wf = experiment.objective.weight_field
    if wf is None or wf.kind != "step":
        return 0
    from pathplan_cli.runlog import field as field_log

    cells = tuple(wf.cells)
    up = field_log.scene(b, cells, 1.0, 1.0, experiment.objective.weights, 0)
    return len(field_log.encode(0, b, cells, 1.0, 1.0)) + len(up.SerializeToString())


def probe(
    scene: Scene, experiment: Experiment, state: LearnerState, until: int, runner: ChunkRunner, path_every: int
) -> Estimate:
    """Time and size of the episodes from ``state.episode`` to ``until``, from a probe."""
    from pathplan_cli.runlog.field import FIELD_EVERY

    remaining = until - state.episode
    if remaining <= 0:
        return Estimate(0, 0, 0.0)
    B = experiment.learning.batch
    st = LearnerState.from_dict(copy.deepcopy(state.to_dict()))
    batches: list[EpisodeBatch] = []
    pace: list[float] = []  # seconds per step of each timed chunk

    def on_chunk(batch: EpisodeBatch, _st: LearnerState) -> None:
        batches.append(batch.copy())  # encoded after the timing: a run encodes on the log's own thread

    run(scene, experiment, st, st.episode + min(B, remaining), runner=runner)  # warm-up: compiling, caches
    t0 = time.perf_counter()
    step = max(B, 100 - 100 % B)
    done = 0
    while done < min(PROBE_EPISODES, remaining - B) and time.perf_counter() - t0 < PROBE_SECONDS:
        n = min(step, remaining - B - done)
        if n <= 0:
            break
        t = time.perf_counter()
        run(scene, experiment, st, st.episode + n, runner=runner, chunk=n, on_chunk=on_chunk)
        pace.append((time.perf_counter() - t) / max(1, int(batches[-1].steps[: batches[-1].n].sum())))
        done += n
    if done == 0:  # a run of one batch: nothing left to time beyond the warm-up
        return Estimate(remaining, FILE_BYTES, 0.0)
    cz = zstandard.ZstdCompressor()
    packed = 0
    sizes: list[int] = []  # every probe episode's message, uncompressed
    steps: list[int] = []
    t = time.perf_counter()
    for batch in batches:
        msgs = _messages(scene, batch)
        packed += len(cz.compress(b"".join(msgs)))
        sizes.extend(len(m) for m in msgs)
        steps.extend(batch.steps[: batch.n].tolist())
    logging = (time.perf_counter() - t) / max(1, sum(steps))  # the log's thread shares the interpreter lock
    # a message's bytes are linear in its steps: the fit at the typical length, times the compression
    x, y = np.asarray(steps, float), np.asarray(sizes, float)
    slope, icpt = np.polyfit(x, y, 1) if np.ptp(x) > 0 else (0.0, float(y.mean()))
    typical = float(np.quantile(x, TYPICAL_QUANTILE))
    per_episode = packed / y.sum() * (icpt + slope * typical) + MESSAGE_BYTES
    robots = scene.size if isinstance(scene, TeamScene) else 1
    paths = remaining // path_every + 1 if path_every else 0
    fields = (remaining // FIELD_EVERY + 1) * _field_bytes(experiment, st.b)
    files = math.ceil(remaining / EPISODES_PER_FILE)
    log_bytes = per_episode * remaining + paths * PATH_BYTES * robots * typical + fields + files * FILE_BYTES
    # per step: the median chunk's learning (a moment's load spike is not the run) and its encoding for the log
    seconds = (float(np.median(pace)) + logging) * typical * remaining
    return Estimate(remaining, int(log_bytes), seconds, done)


def new_run(world: World, experiment: Experiment, path_every: int) -> Estimate:
    """The whole of a new run of ``world`` and ``experiment``, from a probe."""
    from pathplan_cli.core.team import build_scene
    from pathplan_cli.learn.runner import runner_for

    scene = build_scene(world, experiment)
    state = LearnerState.start(experiment, len(world.team))
    return probe(scene, experiment, state, experiment.learning.episodes, runner_for(scene, experiment)[0], path_every)


def together(parts: list[Estimate], workers: int) -> Estimate:
    """Runs side by side: their logs add up; their time is shared evenly by ``workers`` runs at a time."""
    seconds = sum(p.seconds for p in parts) / max(1, min(workers, len(parts)))
    probed = min((p.probed for p in parts if p.probed), default=0)
    return Estimate(sum(p.episodes for p in parts), sum(p.log_bytes for p in parts), seconds, probed)


def check(est: Estimate, disk_dir: Path, force: bool, what: str = "the run", lower: str = "--episodes") -> None:
    """Refuse ``what`` (a run, a sweep) whose log does not fit ``disk_dir``'s free space, or that
    would take more than :data:`MAX_HOURS`, unless ``force``; ``lower``: what the user can lower."""
    if force:
        return
    free = shutil.disk_usage(disk_dir).free
    if est.log_bytes > free:
        raise PathplanError(
            f"{what} needs about {human_bytes(est.log_bytes)} of log but {disk_dir} has "
            f"{human_bytes(free)} free; free some space, lower {lower}, or pass --force"
        )
    if est.seconds > MAX_HOURS * 3600:
        raise PathplanError(
            f"{what} would take about {human_time(est.seconds)} (more than {MAX_HOURS:g} hours); "
            f"lower {lower}, or pass --force"
        )
