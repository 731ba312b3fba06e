"""The compiled fast path: a numba chunk runner that mirrors ``pathplan_cli.learn.reinforce.reference_chunk``.

Modules: ``structs`` (the kernel's named inputs and outputs), ``geometry``
(segment clearance), ``step`` (one step's pieces), ``chunk`` (the kernel),
``tables`` (tabulation, :class:`ChunkRunner`, :func:`make_runner`), ``team`` (several
robots: :class:`TeamRunner`).
"""

from pathplan_cli.fast.tables import MAX_TABLE_CELLS, ChunkRunner, make_runner
from pathplan_cli.fast.team import TeamRunner

__all__ = ["MAX_TABLE_CELLS", "ChunkRunner", "TeamRunner", "make_runner"]
