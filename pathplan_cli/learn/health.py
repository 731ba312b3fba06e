"""Signs that a run has died silently or diverges (docs/model.md): pure checks on the weights and rewards."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from pathplan_cli.learn.reinforce import LearnerState

GROWTH = 1e3
"""|b| grown by more than this factor over its initial size counts as diverging."""


class Window:
    """Running mean of the last ``size`` values in a ring buffer (flat memory)."""

    def __init__(self, size: int) -> None:
        self.buf = np.zeros(size)
        self.n = 0

    def push(self, x: np.ndarray) -> None:
        x = x[-len(self.buf) :]
        idx = (self.n + np.arange(len(x))) % len(self.buf)
        self.buf[idx] = x
        self.n += len(x)

    def full(self) -> bool:
        return self.n >= len(self.buf)

    def mean(self) -> float:
        m = min(self.n, len(self.buf))
        return float(self.buf[:m].mean()) if m else float("nan")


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


def health(
    state: LearnerState, window: Window, initial: list[float] | None = None, before: np.ndarray | None = None
) -> dict[str, str]:
    """Every sign found, by kind (``diverging``, ``b3``, ``dead``). ``before``: b at the chunk's start."""
    found = {}
    b = np.atleast_2d(state.b)  # a weight field: every cell's (a team's per-robot weights: every robot's)
    if initial is not None and before is not None:
        msg = diverging(np.broadcast_to(initial, b.shape), np.reshape(before, b.shape), b)
        if msg is not None:
            found["diverging"] = f"{msg} (episode {state.episode:,})"
    if (b[:, 2] < 0).any():
        c = int(np.argmin(b[:, 2]))
        where = f" in weight-field cell {c} ({b.shape[0]} cells)" if state.b.ndim == 2 else ""
        found["b3"] = (
            f"b3 = {b[c, 2]:.4g} < 0{where} at episode {state.episode:,}: D_clsn now attracts the robot into "
            "obstacles, R will drop to 0 and the updates will stop (clip_weights: true prevents it)"
        )
    if window.full() and window.mean() == 0.0:
        found["dead"] = (
            f"R has been 0 for the last {len(window.buf):,} episodes (episode {state.episode:,}): "
            "every update is 0, the run is dead"
        )
    return found
