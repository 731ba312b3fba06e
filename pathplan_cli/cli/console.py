"""Where the CLI writes: tables on stdout, notes and progress on stderr, ``--json`` as one line."""

from __future__ import annotations

import json
import sys
from typing import Any

from rich.console import Console
from rich.markup import escape

out = Console()
err = Console(stderr=True)


def emit_json(doc: Any) -> None:
    """One JSON object on stdout (no Rich formatting)."""
    sys.stdout.write(json.dumps(doc) + "\n")


def flat_columns(doc: dict, columns) -> dict:
    """``evaluate --json``: one weight vector's entries at the top level; ``initial`` and ``learned`` (``--from``)
    each an entry of their own."""
    if len(columns) != 1:
        return doc
    (name,) = columns
    return {**{k: v for k, v in doc.items() if k != name}, **doc[name]}


def note(msg: str) -> None:
    err.print(f"[yellow]note:[/] {clip(msg)}", highlight=False)


def clip(text: str, limit: int = 2000) -> str:
    """``text`` cut to ``limit`` characters, saying how much was left out."""
    if len(text) <= limit:
        return text
    return f"{text[:limit]} … ({len(text) - limit:,} more characters)"


def warn(msg: str) -> None:
    err.print(f"[bold yellow]warning:[/] {escape(clip(msg))}", highlight=False)
