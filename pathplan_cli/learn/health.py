"""Signs that learning diverges: pure checks on the weights, for ``runs.training.health``."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

GROWTH = 1e3
"""|b| grown by more than this factor over its initial size counts as diverging."""


def diverging(initial: Sequence[float], before: Sequence[float], after: Sequence[float]) -> str | None:
    """A warning if the weights diverge, else ``None``.

    Diverging: ``|b|`` grew by more than :data:`GROWTH` times its initial size,
    or one update ``b_before -> b_after`` was larger than ``|b_before|`` (a
    learning rate ``epsilon`` too large for the rewards' scale). Non-finite
    weights always count.
    """
    b0, b1, b2 = (np.asarray(v, dtype=float) for v in (initial, before, after))
    n0, n1, n2 = (float(np.linalg.norm(v)) for v in (b0, b1, b2))
    if not np.isfinite(b2).all():
        return "the weights b are no longer finite: learning diverged (lower learning.epsilon)"
    if n2 > GROWTH * max(n0, 1e-12):
        return (
            f"|b| = {n2:.3g} has grown {n2 / max(n0, 1e-12):.3g}x from its initial {n0:.3g}: "
            "learning is diverging (lower learning.epsilon)"
        )
    step = float(np.linalg.norm(b2 - b1))
    if n1 > 0 and step > n1:
        return f"one update moved b by {step:.3g}, more than |b| = {n1:.3g}: learning.epsilon is too large"
    return None
