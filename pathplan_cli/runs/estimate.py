"""Before a run: how big its log will be and how long it will take, from a short probe.

The probe runs up to :data:`PROBE_EPISODES` episodes (at most about
:data:`PROBE_SECONDS`) on a copy of the learner's state, so the run itself is
untouched, and encodes and compresses them as the log writer would.
"""

from __future__ import annotations

import copy
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

import zstandard

from pathplan_cli.config import Experiment
from pathplan_cli.core.objective import Scene
from pathplan_cli.core.records import EpisodeBatch
from pathplan_cli.errors import PathplanError
from pathplan_cli.learn.reinforce import ChunkRunner, LearnerState, run

PROBE_EPISODES = 1000
PROBE_SECONDS = 0.5
MAX_HOURS = 24.0
"""A run projected to take longer than this needs ``--force``."""
PATH_BYTES = 64
"""Bytes of a ``/path`` scene per step of its episode (protobuf, uncompressed; an upper bound)."""


@dataclass
class Estimate:
    episodes: int  # still to run
    log_bytes: int  # projected [bytes]
    seconds: float  # projected [s]

    def text(self) -> str:
        return (
            f"{self.episodes:,} episodes: about {human_bytes(self.log_bytes)} of log, about {human_time(self.seconds)}"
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


def probe(
    scene: Scene, experiment: Experiment, state: LearnerState, until: int, runner: ChunkRunner, path_every: int
) -> Estimate:
    """Time and size of the episodes from ``state.episode`` to ``until``, from a probe."""
    from pathplan_cli.runlog.schema import encode_batch

    remaining = until - state.episode
    if remaining <= 0:
        return Estimate(0, 0, 0.0)
    B = experiment.learning.batch
    st = LearnerState.from_dict(copy.deepcopy(state.to_dict()))
    cz = zstandard.ZstdCompressor()
    done = raw = steps = 0

    def on_chunk(batch: EpisodeBatch, _st: LearnerState) -> None:
        nonlocal raw, steps
        raw += len(cz.compress(b"".join(encode_batch(batch))))
        steps += int(batch.steps[: batch.n].sum())

    run(scene, experiment, st, st.episode + min(B, remaining), runner=runner)  # warm-up: compiling, caches
    t0 = time.perf_counter()
    step = max(B, 100 - 100 % B)
    while done < min(PROBE_EPISODES, remaining - B) and time.perf_counter() - t0 < PROBE_SECONDS:
        n = min(step, remaining - B - done)
        if n <= 0:
            break
        run(scene, experiment, st, st.episode + n, runner=runner, chunk=n, on_chunk=on_chunk)
        done += n
    elapsed = time.perf_counter() - t0
    if done == 0:  # a run of one batch: nothing left to time beyond the warm-up
        return Estimate(remaining, 0, 0.0)
    per_ep_bytes = raw / done
    paths = remaining // path_every + 1 if path_every else 0
    log_bytes = int(per_ep_bytes * remaining + paths * PATH_BYTES * steps / done + 64_000)
    return Estimate(remaining, log_bytes, elapsed / done * remaining)


def check(est: Estimate, disk_dir: Path, force: bool) -> None:
    """Refuse a run whose log does not fit ``disk_dir``'s free space, or that would take
    more than :data:`MAX_HOURS`, unless ``force``."""
    if force:
        return
    free = shutil.disk_usage(disk_dir).free
    if est.log_bytes > free:
        raise PathplanError(
            f"the run needs about {human_bytes(est.log_bytes)} of log but {disk_dir} has "
            f"{human_bytes(free)} free; free some space, lower --episodes, or pass --force"
        )
    if est.seconds > MAX_HOURS * 3600:
        raise PathplanError(
            f"the run would take about {human_time(est.seconds)} (more than {MAX_HOURS:g} hours); "
            "lower --episodes, or pass --force"
        )
