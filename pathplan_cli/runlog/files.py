"""Names of the run log: its files, topics and timeline (docs/log-schema.md).

A learning run writes ``log-NNNN.mcap`` files into its run directory; a resumed
run adds the next file. Each file is self-contained and opens in Foxglove:

* ``/config``   JSON (``pathplan.Config``): the resolved world and experiment, once;
* ``/world``    ``foxglove.SceneUpdate``: walls, obstacles, start and goal, once;
* ``/episode``  protobuf ``pathplan.Episode``, one per episode (:mod:`pathplan_cli.runlog.schema`);
* ``/path``     ``foxglove.SceneUpdate``: the path of every ``path_every``-th episode;
* ``/progress`` JSON (``pathplan.Progress``): episodes done and wall time, at every flush.

``log_time`` of episode ``k`` is ``k`` ms, so the timeline is the learning curve.
"""

from __future__ import annotations

import re
from pathlib import Path

from pathplan_cli.errors import PathplanError

FORMAT = "pathplan-log/1"
FILE_GLOB = "log-*.mcap"
FILE_RE = re.compile(r"^log-(\d+)\.mcap$")
NS_PER_EPISODE = 1_000_000
"""``log_time`` [ns] of episode ``k`` is ``k * NS_PER_EPISODE`` (1 ms per episode)."""

TOPIC_CONFIG, TOPIC_WORLD, TOPIC_EPISODE, TOPIC_PATH, TOPIC_PROGRESS = (
    "/config",
    "/world",
    "/episode",
    "/path",
    "/progress",
)


def log_time(k: int) -> int:
    """``log_time`` [ns] of episode ``k``."""
    return int(k) * NS_PER_EPISODE


def file_name(seq: int) -> str:
    """Name of the run's log file number ``seq``."""
    return f"log-{seq:04d}.mcap"


def log_files(run_dir: str | Path) -> list[Path]:
    """The run's log files, in the order they were written (file sequence number)."""
    d = Path(run_dir)
    if d.is_file():
        return [d]
    if not d.is_dir():
        raise PathplanError(f"{d}: no such run directory")
    files = [(int(m.group(1)), p) for p in d.iterdir() if (m := FILE_RE.match(p.name)) and p.is_file()]
    return [p for _, p in sorted(files)]


def next_seq(files: list[Path]) -> int:
    """The sequence number of the file that follows ``files`` (0 for none)."""
    return int(FILE_RE.match(files[-1].name).group(1)) + 1 if files else 0
