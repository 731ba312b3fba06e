"""The ``--force`` flag and the output guard as the commands use them (pathplan_cli.runs.outputs)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

ForceOpt = Annotated[
    bool,
    typer.Option(
        "--force",
        help="Replace existing output files; for learn: run even if the log may not fit the disk or takes over a day.",
    ),
]


def target(path: Path | None, flag: str, suffix: str, force: bool) -> Path | None:
    """``path`` checked as the output of ``flag`` (None passes through)."""
    from pathplan_cli.runs.outputs import check_output

    return None if path is None else check_output(path, flag, suffix, force)
