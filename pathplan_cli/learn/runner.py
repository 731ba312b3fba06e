"""Which chunk runner a scene gets: the compiled kernel where the world allows it, else the NumPy reference."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from pathplan_cli.config import Experiment
from pathplan_cli.core.objective import Scene
from pathplan_cli.core.team import TeamScene
from pathplan_cli.errors import PathplanError
from pathplan_cli.fast import make_runner
from pathplan_cli.learn.reinforce import reference_chunk

SLOWER = "using the NumPy reference loop instead (about 100x slower)"


def _dyadic(x: float) -> bool:
    """``x`` a multiple of some 2^-q (q <= 30): exact sums of it in float64."""
    return any(float(x) * 2.0**q == math.floor(float(x) * 2.0**q) for q in range(31))


def why_slow(scene: Scene | TeamScene, err: PathplanError) -> str:
    """Why the compiled loop refused ``scene``, in the world's terms."""
    if isinstance(scene, TeamScene):
        for name, robot in zip(scene.names, scene.robots, strict=True):
            try:
                make_runner(robot)
            except PathplanError as robot_err:
                return f"robot {name}: {why_slow(robot, robot_err)}"
        return str(err).removeprefix("fast path: ")
    c = scene.candidates
    nonzero = np.abs(c[c != 0])
    s = float(nonzero.min()) if len(nonzero) else 1.0
    if not np.allclose(c / s, np.round(c / s), rtol=0, atol=1e-9):  # i*0.05 is not exactly i times 0.05
        return "this world's candidate velocities are not all multiples of one step"
    if not _dyadic(s):
        return (
            f"this world's candidate step {s:g} is not a power-of-two fraction (such as 1, 0.5 or 0.25), "
            "so positions are not exact in float64 for the compiled loop"
        )
    if not all(_dyadic(x) for x in scene.start):
        start = ", ".join(f"{x:g}" for x in scene.start)
        return (
            f"this world's start ({start}) is not a multiple of a power-of-two fraction, "
            "so positions are not exact in float64 for the compiled loop"
        )
    return str(err).removeprefix("fast path: ").split("; use ")[0]


def runner_for(scene: Scene | TeamScene, experiment: Experiment) -> tuple[Callable, str | None]:
    """The compiled runner where the world allows it (a robot alone or a team), else the NumPy reference.

    Returns ``(runner, note)``; ``note`` says in the world's terms why the slow
    reference is used, ``None`` otherwise.
    """
    try:
        return make_runner(scene, experiment), None
    except PathplanError as err:
        return reference_chunk, f"{why_slow(scene, err)}; {SLOWER}"
