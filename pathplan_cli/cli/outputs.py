"""The ``--force`` flag and the output guard as the commands use them (pathplan_cli.runs.outputs)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

ForceOpt = Annotated[
    bool,
    typer.Option(
        "--force",
        help="Replace existing output files (never a file of a run directory).",
    ),
]


def target(path: Path | None, flag: str, suffix: str, force: bool) -> Path | None:
    """``path`` checked as the output of ``flag`` (None passes through)."""
    from pathplan_cli.runs.outputs import check_output

    return None if path is None else check_output(path, flag, suffix, force)
