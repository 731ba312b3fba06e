"""The ``pathplan`` command line: parse, call the library, report.

Exit codes: 0 success, 2 bad input (a clear message, no traceback),
1 internal error, 130 interrupted by Ctrl-C or SIGTERM (work done so far is kept).
Each command lives in the module of its group; this one wires them up.
"""

from __future__ import annotations

import functools
import os
import signal
import sys
import traceback
from collections.abc import Callable
from typing import Annotated, Any

import typer
import typer.core
from rich.markup import escape

import pathplan_cli
from pathplan_cli.cli import bench, inspect, learn, plan, report, reproduce, sweep, tune, worlds
from pathplan_cli.cli.console import clip, err, out
from pathplan_cli.errors import PathplanError

app = typer.Typer(
    name="pathplan",
    help="Mobile-robot path planning as a discrete optimisation, with weights learned by REINFORCE.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)

# Flags take no value: show none in --help (Typer would print "<bool>").
_display_type_rich = typer.core.TyperOption.display_type_rich
typer.core.TyperOption.display_type_rich = lambda self, ctx: None if self.is_flag else _display_type_rich(self, ctx)


_debug_flag = False  # set by --debug for this invocation


def debug() -> bool:
    """``--debug`` or ``PATHPLAN_DEBUG=1``: internal errors show their traceback."""
    return _debug_flag or os.environ.get("PATHPLAN_DEBUG", "") not in ("", "0")


def user_message(e: BaseException) -> str | None:
    """The exit-2 message for an error the user caused, ``None`` for a bug."""
    if isinstance(e, PathplanError):
        return str(e)
    if isinstance(e, OSError):  # a path the user named: unreadable, unwritable, a full disk
        what = e.strerror or type(e).__name__
        name = e.filename if e.filename is not None else None
        return f"{name}: {what}" if name is not None else f"{what} (errno {e.errno})"
    if isinstance(e, MemoryError):
        return "not enough memory for this world and experiment (reduce the candidate set, the obstacles or --episodes)"
    return None


def fail(e: Exception) -> typer.Exit:
    """Print ``e`` as a user error (exit 2) or an internal one (exit 1)."""
    msg = user_message(e)
    if msg is not None:
        err.print(f"[bold red]error:[/] {escape(clip(msg))}", highlight=False, markup=True, soft_wrap=True)
        return typer.Exit(2)
    if debug():
        err.print(traceback.format_exc(), markup=False, highlight=False, end="")
    err.print(
        f"[bold red]internal error:[/] {type(e).__name__}: {escape(clip(str(e)))} — this is a bug; "
        "rerun with PATHPLAN_DEBUG=1 for the traceback",
        highlight=False,
        soft_wrap=True,
    )
    return typer.Exit(1)


def reports(fn: Callable) -> Callable:
    """User errors -> exit 2 with a message naming the input; anything else -> exit 1."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except (typer.Exit, typer.Abort, KeyboardInterrupt):
            raise
        except Exception as e:
            raise fail(e) from None

    return wrapper


for command in (plan.plan, learn.learn, inspect.evaluate, inspect.plot, inspect.replay, bench.bench):
    app.command()(reports(command))
app.command()(reports(sweep.sweep))
app.command()(reports(tune.tune))
app.command()(reports(reproduce.reproduce))
app.add_typer(report.group(reports), name="report")
app.add_typer(worlds.group(reports), name="worlds")


def _version(value: bool) -> None:
    if value:
        out.print(f"pathplan {pathplan_cli.__version__}", highlight=False)
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version and exit.")
    ] = False,
    debug_: Annotated[
        bool, typer.Option("--debug", help="Show the traceback of an internal error (as PATHPLAN_DEBUG=1).")
    ] = False,
) -> None:
    """Mobile-robot path planning as a discrete optimisation, with weights learned by REINFORCE."""
    global _debug_flag
    _debug_flag = debug_


def _sigterm(signum, frame) -> None:
    raise KeyboardInterrupt


def main() -> None:
    """Console entry point: user errors exit 2, anything unexpected exits 1, an interrupt 130."""
    signal.signal(signal.SIGTERM, _sigterm)  # `learn` installs its own graceful stop on top
    try:
        app()
    except KeyboardInterrupt:
        err.print("interrupted")
        sys.exit(130)
    except SystemExit:
        raise
    except Exception as e:  # raised outside a command (option parsing, a callback)
        sys.exit(fail(e).exit_code)
