"""Which chunk runner a scene gets: the compiled kernel where the world allows it, else the NumPy reference."""

from __future__ import annotations

from collections.abc import Callable

from pathplan_cli.config import Experiment
from pathplan_cli.core.objective import Scene
from pathplan_cli.core.team import TeamScene
from pathplan_cli.fast import MAX_TABLE_CELLS, FastPathRefused, Reason, Refusal, make_runner
from pathplan_cli.learn.reinforce import reference_chunk

SLOWER = "using the NumPy reference loop instead (about 100x slower)"
_INEXACT = "so positions are not exact in float64 for the compiled loop"


def why_slow(refusal: Refusal) -> str:
    """Why the compiled loop refused a world, in the world's terms."""
    r, why = refusal.reason, ""
    if r is Reason.NOT_ONE_STEP:
        why = "this world's candidate velocities are not all multiples of one step"
    elif r is Reason.STEP_NOT_DYADIC:
        why = (
            f"this world's candidate step {refusal.step:g} is not a power-of-two fraction (such as 1, 0.5 or 0.25), "
            + _INEXACT
        )
    elif r is Reason.START_NOT_DYADIC:
        start = ", ".join(f"{x:g}" for x in refusal.start)
        why = f"this world's start ({start}) is not a multiple of a power-of-two fraction, " + _INEXACT
    elif r is Reason.BEYOND_EXACT:
        why = (
            f"this world's positions (start plus multiples of the step {refusal.step:g}) reach beyond 2^52 "
            f"multiples of its finest power-of-two fraction, {_INEXACT}"
        )
    elif r is Reason.TABLE_TOO_LARGE:
        why = (
            f"the compiled loop's lattice table would have {refusal.cells:.3g} cells (more than "
            f"{MAX_TABLE_CELLS:.0e}); a coarser candidates.step makes it smaller"
        )
    elif r is Reason.NOT_A_DISC:
        why = "this world's candidate set is not a symmetric disc of lattice velocities"
    return f"robot {refusal.robot}: {why}" if refusal.robot else why


def runner_for(scene: Scene | TeamScene, experiment: Experiment) -> tuple[Callable, str | None]:
    """The compiled runner where the world allows it (a robot alone or a team), else the NumPy reference.

    Returns ``(runner, note)``; ``note`` says in the world's terms why the slow
    reference is used, ``None`` otherwise.
    """
    try:
        return make_runner(scene), None
    except FastPathRefused as err:
        return reference_chunk, f"{why_slow(err.refusal)}; {SLOWER}"
