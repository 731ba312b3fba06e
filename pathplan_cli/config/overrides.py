"""Command-line values laid over an experiment, validated like a file."""

from __future__ import annotations

import math
from typing import Any

from pathplan_cli.config.experiment import Experiment
from pathplan_cli.config.load import parse
from pathplan_cli.config.messages import InvalidConfig, format_loc, shown
from pathplan_cli.errors import PathplanError

_FLAGS = {
    ("objective", "weights"): "--weights",
    ("objective", "weight_field", "cells", 0): "--weight-field NX",
    ("objective", "weight_field", "cells", 1): "--weight-field NY",
    ("objective", "weight_field"): "--weight-field",
    ("policy", "temperature"): "--temperature",
    ("learning", "seed"): "--seed",
    ("learning", "episodes"): "--episodes",
    ("learning", "epsilon"): "--epsilon",
    ("learning", "batch"): "--batch",
}
"""A field's path in the experiment -> the flag that sets it (the longest path that matches wins)."""
_KEYS = {path[-1]: path for path in _FLAGS if len(path) == 2}
"""``with_overrides``' keys -> the field each one replaces."""


def flag_name(loc: tuple[Any, ...]) -> str:
    """The name a problem at ``loc`` is reported under: its flag, with what follows it (``--weights[1]``)."""
    for n in range(len(loc), 1, -1):
        if loc[:n] in _FLAGS:
            rest = format_loc(loc[n:]) if loc[n:] else ""
            return _FLAGS[loc[:n]] + ("" if not rest else rest if rest.startswith("[") else "." + rest)
    return format_loc(loc)


def with_overrides(exp: Experiment, **changes: Any) -> Experiment:
    """A copy of ``exp`` with single values replaced (CLI flags); ``None`` keeps a value.

    Keys: ``weights``, ``weight_field``, ``temperature``, ``seed``, ``episodes``, ``epsilon``, ``batch``.
    The result is validated again, so a bad flag is reported like a bad file, under the flag's name.
    """
    data = exp.model_dump()
    for key, value in changes.items():
        if value is not None:
            section, name = _KEYS[key]
            data[section][name] = value
    try:
        return parse(Experiment, data, "command-line options")
    except InvalidConfig as err:
        raise InvalidConfig(err.source, "invalid value", err.problems, flag_name) from None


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
