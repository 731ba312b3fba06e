"""Why the compiled loop refuses a world, as data: :class:`Refusal` on :class:`FastPathRefused`.

:func:`pathplan_cli.fast.make_runner` raises it when a robot's world cannot be tabulated
exactly (``tables`` module docstring); the caller words it (``learn.runner.why_slow``).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from pathplan_cli.errors import PathplanError


class Reason(Enum):
    """What the tabulation needs and the world lacks."""

    NOT_ONE_STEP = "the candidate velocities are not all multiples of one step"
    STEP_NOT_DYADIC = "the candidate step is not a multiple of a power of two"
    START_NOT_DYADIC = "the start is not a multiple of a power of two"
    BEYOND_EXACT = "positions reach beyond the range where they are exact in float64"
    TABLE_TOO_LARGE = "the lattice table would exceed MAX_TABLE_CELLS"
    NOT_A_DISC = "the candidate set is not a symmetric lattice disc in vx, vy order"


@dataclass(frozen=True)
class Refusal:
    """The reason and the world's quantities it concerns: the candidate ``step``, the ``start``,
    the table's ``cells`` (for TABLE_TOO_LARGE) and, in a team, the ``robot``'s name."""

    reason: Reason
    step: float
    start: tuple[float, ...]
    cells: int = 0
    robot: str | None = None


class FastPathRefused(PathplanError):
    """The compiled loop cannot run this world exactly; ``refusal`` says why."""

    def __init__(self, refusal: Refusal) -> None:
        self.refusal = refusal
        who = f"robot {refusal.robot}: " if refusal.robot else ""
        super().__init__(f"fast path: {who}{refusal.reason.value} (use the NumPy reference loop)")
