"""``pathplan learn``'s progress bar, a sink of the run (:mod:`pathplan_cli.runs.sinks`)."""

from __future__ import annotations

from rich.markup import escape

from pathplan_cli.cli import render
from pathplan_cli.cli.console import err
from pathplan_cli.runs.sinks import Chunk, Sink, Start


def progress_bar(quiet: bool):
    """A bar on stderr that fits 80 columns: learn, bar, %, ep/s, time left, mean R, b (``bname``: which)."""
    from rich.progress import BarColumn, Progress, TaskProgressColumn, TextColumn, TimeRemainingColumn

    return Progress(
        TextColumn("[bold]learn"),
        BarColumn(bar_width=14),
        TaskProgressColumn(),
        TextColumn("{task.fields[rate]}"),
        TimeRemainingColumn(compact=True),
        TextColumn("R̄ {task.fields[rbar]}  {task.fields[bname]}{task.fields[b]}"),
        console=err,
        disable=quiet,
        redirect_stdout=False,
        redirect_stderr=False,
    )


class Bar(Sink):
    """The run's progress bar on stderr, and its notes and warnings above it (``--quiet``: the notes only)."""

    def __init__(self, quiet: bool) -> None:
        self.progress = progress_bar(quiet)
        self.task = self.progress.add_task("learn", total=None, rate="-", rbar="-", bname="b", b="-")
        self.row: int | None = None

    def on_start(self, run: Start) -> None:
        self.progress.start()  # a bad run directory has failed before any bar is drawn
        self.row, label = run.row
        if label:
            self.progress.console.print(
                f"b* below: the weights of {label}, as in the summary", highlight=False, markup=False
            )
            self.progress.update(self.task, bname="b* ")

    def on_chunk(self, c: Chunk) -> None:
        b = render.fmt_weights(c.state.b if c.state.b.ndim == 1 else c.state.b[self.row])
        rate, rbar = render.fmt_rate(c.rate), f"{c.mean_R:.3f}"
        self.progress.update(self.task, total=c.total, completed=c.state.episode, rate=rate, rbar=rbar, b=b)

    def on_end(self, state, ok: bool) -> None:
        self.progress.stop()

    def on_message(self, text: str, warning: bool) -> None:
        if warning:
            self.progress.console.print(f"[bold yellow]warning:[/] {escape(text)}")
        else:
            self.progress.console.print(text, highlight=False, markup=False, soft_wrap=True)
