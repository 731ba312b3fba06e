"""Every robot's outcome in every episode of a log, as ``(n, R)`` arrays (``replay --export-csv``).

:class:`~pathplan_cli.runlog.reader.LogData` holds the team's scalars; a team's robots are in each
``/episode`` message's ``robots`` (docs/log-schema.md), read here in one pass through protobuf.
"""

from __future__ import annotations

import numpy as np

from pathplan_cli.runlog import decode
from pathplan_cli.runlog.chunks import Scan, chunks, messages
from pathplan_cli.runlog.files import TOPIC_EPISODE
from pathplan_cli.runlog.reader import LogData

ROBOT_FIELDS = ("steps", "arrived", "arrival_time", "n_collisions", "min_clearance", "R", "R_time", "R_dist")
"""Per robot and episode; ``arrival_time`` -1 on a timeout, ``n_collisions`` with obstacles and walls."""


def robot_table(log: LogData) -> dict[str, np.ndarray]:
    """:data:`ROBOT_FIELDS` -> ``(len(log), R)`` in ``log.index`` order (R robots of ``log.world.team``);
    an episode logged twice keeps its later copy, as in ``log``. One robot: the log's own columns."""
    R = len(log.world.team)
    if R == 1:
        return {name: getattr(log, name)[:, None].copy() for name in ROBOT_FIELDS}
    out = {name: np.zeros((len(log), R), float) for name in ROBOT_FIELDS}
    out["arrival_time"][:] = -1
    for f in log.files:
        scan = _fill(f, log.index, out, True)
        if scan.indexed and scan.damaged_chunks:
            _fill(f, log.index, out, False)  # as the reader does: a stream may reach more
    for name in ("steps", "arrival_time", "n_collisions"):
        out[name] = out[name].astype(np.int64)
    out["arrived"] = out["arrived"].astype(bool)
    return out


def _fill(path, index: np.ndarray, out: dict, use_index: bool) -> Scan:
    scan, channels = Scan(path), {}
    try:
        with open(path, "rb") as fh:
            for chunk, mindex in chunks(fh, scan, channels, use_index):
                try:
                    msgs = messages(chunk, channels, mindex)
                except Exception as err:  # noqa: BLE001 - a damaged chunk, as in read_log
                    scan.damaged(err)
                    continue
                for data in msgs.datas(TOPIC_EPISODE):
                    _row(data, index, out)
    except OSError:
        pass  # read_log has reported what it could not read
    return scan


def _row(data: bytes, index: np.ndarray, out: dict) -> None:
    try:
        m = decode.parse(data)
    except Exception:  # noqa: BLE001 - counted by read_log
        return
    i = int(np.searchsorted(index, m.index))
    if i >= len(index) or index[i] != m.index:
        return
    for r, rob in enumerate(m.robots):
        steps = len(rob.x) - 1
        arrival = rob.arrival_time if rob.arrived else -1
        values = (
            steps,
            rob.arrived,
            arrival,
            len(rob.collision_steps),
            rob.min_clearance,
            rob.R,
            rob.R_time,
            rob.R_dist,
        )
        for name, v in zip(ROBOT_FIELDS, values, strict=True):
            out[name][i, r] = v
