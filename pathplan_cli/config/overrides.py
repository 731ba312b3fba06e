"""Command-line values laid over an experiment, validated like a file."""

from __future__ import annotations

import math
from typing import Any

from pathplan_cli.config.experiment import Experiment
from pathplan_cli.config.load import parse
from pathplan_cli.config.messages import shown
from pathplan_cli.errors import PathplanError

_SECTION = {
    "weights": "objective",
    "weight_field": "objective",
    "temperature": "policy",
    "seed": "learning",
    "episodes": "learning",
    "epsilon": "learning",
    "batch": "learning",
}
"""Flag -> the experiment section that holds it."""


def with_overrides(exp: Experiment, **changes: Any) -> Experiment:
    """A copy of ``exp`` with single values replaced (CLI flags); ``None`` keeps a value.

    Keys: ``weights``, ``temperature``, ``seed``, ``episodes``, ``epsilon``, ``batch``.
    The result is validated again, so a bad flag is reported like a bad file.
    """
    data = exp.model_dump()
    for key, value in changes.items():
        if value is not None:
            data[_SECTION[key]][key] = value
    try:
        return parse(Experiment, data, "command-line options")
    except PathplanError as err:
        text = str(err).replace("invalid experiment file", "invalid value")
        text = text.replace("`objective.weight_field.cells[0]`", "`--weight-field` NX (cells along x)")
        text = text.replace("`objective.weight_field.cells[1]`", "`--weight-field` NY (cells along y)")
        for key, section in _SECTION.items():
            text = text.replace(f"`{section}.{key}", f"`--{key}")
        raise PathplanError(text) from None


def parse_cells(text: str) -> dict:
    """``"4,4"`` -> ``{"cells": [4, 4]}`` (``--weight-field``); raises PathplanError otherwise."""
    parts = [p.strip() for p in text.split(",")]
    try:
        vals = [int(p) for p in parts]
    except ValueError:
        raise PathplanError(f"--weight-field: expected two integers like 4,4, got {shown(text)}") from None
    if len(vals) != 2:
        raise PathplanError(f"--weight-field: expected two integers like 4,4, got {shown(text)}")
    return {"cells": vals}


def parse_weights(text: str) -> tuple[float, float, float]:
    """``"1,1,1"`` -> ``(1.0, 1.0, 1.0)``; raises PathplanError otherwise."""
    parts = [p.strip() for p in text.split(",")]
    try:
        vals = tuple(float(p) for p in parts)
    except ValueError:
        raise PathplanError(f"--weights: expected three numbers like 1,1,1, got {shown(text)}") from None
    if len(vals) != 3 or not all(math.isfinite(v) for v in vals):
        raise PathplanError(f"--weights: expected three finite numbers like 1,1,1, got {shown(text)}")
    return vals  # type: ignore[return-value]
