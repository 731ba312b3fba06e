"""The compiled fast path: one numba loop over R >= 1 robots that mirrors ``pathplan_cli.learn.reinforce.reference_chunk``.

Modules: ``structs`` (the loop's named inputs and outputs), ``geometry`` (segment
clearance), ``step`` (one robot step's pieces), ``learning`` (reward, update, weight
row), ``loop`` (the episode loop, with the deterministic argmin as a mode), ``tables``
(tabulation, :class:`ChunkRunner`, :func:`make_runner`), ``refusal`` (why a world is refused, as data),
``cache`` (numba's cache directory, keyed on all the compiled sources).
"""

from pathplan_cli.fast.cache import keyed_cache

with keyed_cache():  # every compiled module is decorated inside: numba fixes a cache's directory then
    from pathplan_cli.fast.refusal import FastPathRefused, Reason, Refusal
    from pathplan_cli.fast.tables import MAX_TABLE_CELLS, ChunkRunner, make_runner

__all__ = ["MAX_TABLE_CELLS", "ChunkRunner", "FastPathRefused", "Reason", "Refusal", "make_runner"]
