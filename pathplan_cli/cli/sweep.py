"""``pathplan sweep``: every run of a sweep spec on a process pool or Ray, with one progress bar."""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

from pathplan_cli.cli.console import err, out
from pathplan_cli.cli.learn import StopFlag
from pathplan_cli.errors import PathplanError
from pathplan_cli.runs.executors import CHOICES

ExecutorName = StrEnum("ExecutorName", {c: c for c in CHOICES})
EXECUTOR_HELP = (
    "local: this machine (in this process with --workers 1, else a process pool); inprocess: one run after "
    "another here; pool: a process pool here; ray: each job a Ray task."
)


def _progress(quiet: bool):
    from rich.progress import BarColumn, Progress, TaskProgressColumn, TextColumn, TimeRemainingColumn

    return Progress(
        TextColumn("[bold]sweep"),
        BarColumn(bar_width=20),
        TaskProgressColumn(),
        TextColumn("{task.fields[runs]} runs"),
        TextColumn("{task.fields[rate]} ep/s"),
        TimeRemainingColumn(compact=True),
        TextColumn("{task.fields[failed]}"),
        console=err,
        disable=quiet,
    )


def _table(result) -> object:
    from rich.table import Table

    t = Table(title=f"sweep: {result.out}", title_justify="left")
    for c in ("run", "status", "R_before", "R_last", "b"):
        t.add_column(c, justify="left" if c in ("run", "status") else "right", overflow="fold")
    import csv

    with open(result.out / "summary.csv", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    for row in rows:
        status = row["status"] if row["status"] == "done" else f"[yellow]{row['status']}[/]"
        b = " ".join(row[k][:6] for k in ("b1", "b2", "b3", "b_rep", "b_att") if row.get(k))  # a team's too
        t.add_row(row["name"], status, row["R_before"][:6], row["R_last"][:6], b)
    return t


def sweep(
    spec: Annotated[Path, typer.Argument(help="Sweep spec YAML (docs/sweep.md).")],
    out_dir: Annotated[
        Path | None, typer.Option("--out", "-o", help="Output directory (default runs/sweep-<spec name>).")
    ] = None,
    executor: Annotated[ExecutorName, typer.Option("--executor", help=EXECUTOR_HELP)] = ExecutorName.local,
    workers: Annotated[
        int | None, typer.Option("--workers", "-j", help="Runs at a time (default: the machine's cores).")
    ] = None,
    address: Annotated[
        str | None, typer.Option("--address", help="Ray cluster to join (default: start a local Ray).")
    ] = None,
    no_plots: Annotated[bool, typer.Option("--no-plots", help="Summary tables only, no figures.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")] = False,
    force: Annotated[
        bool, typer.Option("--force", help="Run even if the sweep's logs may not fit the disk or it takes over a day.")
    ] = False,
) -> None:
    """Run every point of a sweep spec (worlds x grid), resumably; write summary.csv, summary.md and figures."""
    from pathplan_cli.config import load_sweep
    from pathplan_cli.runs import executors
    from pathplan_cli.runs.sweep import run_sweep

    ex = executors.make(executor.value, workers, address)
    sw = load_sweep(spec)  # every error in the spec, its worlds and its runs: before any run starts
    out_dir = out_dir or Path("runs") / f"sweep-{sw.spec.name}"
    workers_text = f"{ex.workers} workers" if ex.workers else "the cluster's CPUs"
    err.print(f"{len(sw.points)} runs into {out_dir} on {ex.name} ({workers_text})", highlight=False)
    progress = _progress(quiet)
    task = progress.add_task("sweep", total=None, runs="-", rate="-", failed="")

    def on_progress(p) -> None:
        progress.start()
        failed = f"[red]{p.failed} failed[/]" if p.failed else ""
        runs = f"{p.runs_done}/{p.runs_total}"
        progress.update(
            task, total=p.episodes_total, completed=p.episodes, runs=runs, rate=f"{p.rate / 1000:.1f}k", failed=failed
        )

    with StopFlag() as stop, ex:
        try:
            result = run_sweep(
                sw,
                out_dir,
                ex,
                on_progress=on_progress,
                should_stop=stop,
                plots=not no_plots,
                force=force,
                on_estimate=lambda est: err.print(f"left to run: {est.text()}", highlight=False),
            )
        finally:
            progress.stop()
    out.print(_table(result))
    out.print("files: " + ", ".join(str(f) for f in result.files), highlight=False)
    if result.interrupted:
        err.print("interrupted: run the same command again to finish the sweep")
        raise typer.Exit(130)
    if result.failed:
        for r in result.failed:
            err.print(f"[bold red]failed:[/] {r.name}: {r.error}", highlight=False)
        raise PathplanError(f"{len(result.failed)} of {len(result.runs)} runs failed (summary.md lists them)")
