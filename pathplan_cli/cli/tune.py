"""``pathplan tune``: tune the weights with REINFORCE or a black-box tuner at an equal episode budget."""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Annotated

import typer

from pathplan_cli.cli.console import err, out
from pathplan_cli.cli.learn import StopFlag
from pathplan_cli.cli.options import DEFAULT_EXPERIMENT, DEFAULT_WORLD, ExperimentOpt, SeedOpt
from pathplan_cli.cli.sweep import EXECUTOR_HELP, ExecutorName
from pathplan_cli.errors import PathplanError
from pathplan_cli.learn import tuners

WorldsArg = Annotated[
    list[str] | None,
    typer.Argument(help="Worlds tuned for together (paths, bundled names, or a folder of YAML worlds)."),
]


def parse_box(text: str) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in text.split(","))
    except ValueError:
        raise PathplanError(f"--box {text}: expected LO,HI, two numbers, e.g. 0.01,100") from None
    return lo, hi


def world_files(names: list[str]) -> list[str]:
    """Each name as given, a folder replaced by its ``*.yaml`` files in name order."""
    files: list[str] = []
    for name in names:
        p = Path(name)
        if p.is_dir():
            found = sorted(str(f) for f in p.glob("*.yaml"))
            if not found:
                raise PathplanError(f"{name}: a folder without any .yaml world")
            files.extend(found)
        else:
            files.append(name)
    return files


def weights_text(names: list[str], weights: list) -> str:
    """The returned weights to full precision, named where they are more than ``b1, b2, b3``."""
    import numpy as np

    flat = [float(x) for x in np.ravel(weights)]
    if names == ["b1", "b2", "b3"]:
        return ", ".join(repr(x) for x in flat)
    return ", ".join(f"{name} {x!r}" for name, x in zip(names, flat, strict=True))


def _progress(quiet: bool):
    from rich.progress import BarColumn, Progress, TaskProgressColumn, TextColumn, TimeRemainingColumn

    return Progress(
        TextColumn("[bold]tune {task.fields[method]}"),
        BarColumn(bar_width=20),
        TaskProgressColumn(),
        TimeRemainingColumn(compact=True),
        TextColumn("best score {task.fields[best]}"),
        console=err,
        disable=quiet,
    )


def tune(
    worlds: WorldsArg = None,
    experiment: ExperimentOpt = DEFAULT_EXPERIMENT,
    method: Annotated[str, typer.Option("--method", "-m", help=tuners.help_text())] = "reinforce",
    budget: Annotated[int, typer.Option("--budget", "-b", help="Episodes a method may simulate in all.")] = 100_000,
    seed: SeedOpt = None,
    out_dir: Annotated[
        Path | None, typer.Option("--out", "-o", help="Tune directory (default runs/tune-<time>-<method>).")
    ] = None,
    n: Annotated[
        int, typer.Option("--episodes-per-eval", "-n", help="Episodes per world per score (black-box methods).")
    ] = 100,
    box: Annotated[
        str, typer.Option("--box", help="LO,HI: every weight searched log-uniformly in [LO, HI].")
    ] = "0.01,100",
    holdout: Annotated[
        int, typer.Option("--holdout", help="Held-out episodes per world per scored weight vector.")
    ] = 10_000,
    holdout_seed: Annotated[
        int | None,
        typer.Option("--holdout-seed", min=0, help="Seed of the held-out episodes (default seed + 1,000,000)."),
    ] = None,
    executor: Annotated[ExecutorName, typer.Option("--executor", help=EXECUTOR_HELP)] = ExecutorName.local,
    workers: Annotated[
        int | None,
        typer.Option(
            "--workers",
            "-j",
            help="Evaluations scored at a time (default 1: in this process; with --address: the cluster's CPUs).",
        ),
    ] = None,
    address: Annotated[
        str | None, typer.Option("--address", help="Ray cluster to join (with --executor ray; default: a local Ray).")
    ] = None,
    no_plots: Annotated[bool, typer.Option("--no-plots", help="No figure.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")] = False,
    force: Annotated[bool, typer.Option("--force", help="Run even if projected to take more than 24 hours.")] = False,
) -> None:
    """Tune the weights (b1, b2, b3, a team's interaction weights too) for one or several worlds within
    --budget episodes; score the result on held-out episodes."""
    from pathplan_cli import config
    from pathplan_cli.learn.scoring import Worlds, start_weights
    from pathplan_cli.runs import estimate, executors
    from pathplan_cli.runs import tune as tn

    ex = executors.make(executor.value, workers if workers is not None or address else 1, address)
    files = world_files(worlds or [DEFAULT_WORLD])
    ws_cfg = [config.load_world(f) for f in files]
    e = config.with_overrides(config.load_experiment(experiment), seed=seed)
    spec = tn.Spec(method, budget, e.learning.seed, n, parse_box(box), holdout, holdout_seed)
    n_used = tn.check(spec, len(ws_cfg), start_weights(ws_cfg, e))
    out_dir = out_dir or Path("runs") / f"tune-{time.strftime('%Y%m%d-%H%M%S')}-{method}"
    tn.check_out(out_dir)
    ws = Worlds(ws_cfg, e)
    for msg in ws.notes:
        err.print(msg, highlight=False, markup=False, soft_wrap=True)
    seconds = tn.estimate_seconds(ws, spec)
    m = tuners.get(method)
    held = (len(tn.checkpoints(m.spends(spec.budget))) + 1) * holdout * len(ws_cfg)
    evals = f", {n_used} episodes per world per score" if m.scores else ""
    err.print(
        f"tune {method}: {m.spends(spec.budget):,} episodes{evals} + at most {held:,} held-out "
        f"on {len(ws_cfg)} world{'s' * (len(ws_cfg) > 1)}: about {estimate.human_time(seconds)}",
        highlight=False,
    )
    if seconds > estimate.MAX_HOURS * 3600 and not force:
        raise PathplanError(
            f"the tune would take about {estimate.human_time(seconds)} (more than {estimate.MAX_HOURS:g} hours); "
            "lower --budget or --holdout, or pass --force"
        )
    progress = _progress(quiet)
    task = progress.add_task("tune", total=max(spec.budget, 1), method=method, best="-")

    def on_progress(used: int, total: int, best: float | None) -> None:
        progress.update(task, completed=used, best="-" if best is None or not math.isfinite(best) else f"{best:.3f}")

    with StopFlag() as stop, ex:
        progress.start()
        try:
            res = tn.tune(ws_cfg, e, spec, out_dir, ex, on_progress, stop, prepared=ws, plots=not no_plots)
        finally:
            progress.stop()
    from rich.table import Table

    t = Table(title=f"tune: {out_dir}", title_justify="left", show_header=False)
    t.add_row("method", method)
    t.add_row("worlds", ", ".join(w.name for w in ws_cfg[:5]) + (", ..." if len(ws_cfg) > 5 else ""))
    t.add_row("episodes used", f"{res.used:,} of {spec.budget:,} ({res.evaluations:,} evaluations)")
    t.add_row("weights", weights_text(ws.names, res.weights))
    t.add_row(
        "held-out R",
        f"{res.holdout['R']:.4f} ± {res.holdout['se']:.4f} (s.e.; {holdout:,} episodes per world, seed {spec.held_seed})",
    )
    t.add_row("wall time", f"{res.wall_seconds:.1f} s tuning")
    out.print(t)
    out.print("files: " + ", ".join(str(f) for f in res.files), highlight=False, soft_wrap=True)
    if stop():
        err.print("interrupted: the trace so far is kept; the weights shown are the best found before the stop")
        raise typer.Exit(130)
