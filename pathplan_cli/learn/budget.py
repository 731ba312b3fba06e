"""The episode budget of a tune: one counter for every method, refusing to be exceeded.

Every simulated episode a tuner uses - a REINFORCE learning episode or one
episode of a candidate's score - is charged here *before* it is simulated;
a charge that would take the total past the budget raises instead. Held-out
scoring of the returned weights is the experimenter's, not the tuner's, and
is counted separately (:attr:`Budget.holdout`).
"""

from __future__ import annotations

from dataclasses import dataclass


class BudgetExceeded(RuntimeError):
    """A tuner asked for more episodes than its budget has left: a bug in the tuner's loop."""


@dataclass
class Budget:
    """``total`` episodes; ``used`` so far; ``holdout``: held-out episodes, outside the budget."""

    total: int
    used: int = 0
    holdout: int = 0

    @property
    def left(self) -> int:
        return self.total - self.used

    def can(self, episodes: int) -> bool:
        return episodes <= self.left

    def charge(self, episodes: int) -> None:
        """Count ``episodes`` about to be simulated; raises :class:`BudgetExceeded` past the total."""
        if episodes < 0:
            raise ValueError(f"cannot charge {episodes} episodes")
        if not self.can(episodes):
            raise BudgetExceeded(f"{episodes} more episodes would exceed the budget ({self.used} of {self.total} used)")
        self.used += episodes
