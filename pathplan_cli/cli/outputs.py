"""The ``--force`` flag and the output guard as the commands use them (pathplan_cli.runs.outputs)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer


def force_option(help: str) -> Any:
    """A command's ``--force``, with its help saying what it does for that command."""
    return Annotated[bool, typer.Option("--force", help=help)]


ForceOpt = force_option("Replace existing output files (never a file of a run directory).")


def target(path: Path | None, flag: str, suffix: str, force: bool) -> Path | None:
    """``path`` checked as the output of ``flag`` (None passes through)."""
    from pathplan_cli.runs.outputs import check_output

    return None if path is None else check_output(path, flag, suffix, force)
