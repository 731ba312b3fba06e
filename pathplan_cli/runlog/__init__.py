"""The run log: episode records <-> MCAP files that Foxglove opens (docs/log-schema.md).

files (names, topics, timeline), schema (``pathplan.Episode`` and its fast encoder),
scenes (Foxglove ``/world`` and ``/path``), writer (:class:`RunLog`), chunks (damage-
tolerant chunk access on the ``mcap`` library), decode (``/episode`` scalars in bulk),
reader (:func:`read_log`, :class:`LogData`), robots (a team's per-robot outcomes, read again).
"""

from pathplan_cli.runlog.files import NS_PER_EPISODE, log_files
from pathplan_cli.runlog.reader import LogData, read_log
from pathplan_cli.runlog.writer import RunLog

__all__ = ["NS_PER_EPISODE", "LogData", "RunLog", "log_files", "read_log"]
