"""``pathplan learn``: a REINFORCE run with a progress bar, stopped cleanly by Ctrl-C or SIGTERM."""

from __future__ import annotations

import contextlib
import signal
from pathlib import Path
from typing import Annotated, Any

import typer

from pathplan_cli.cli import render
from pathplan_cli.cli.console import err, out
from pathplan_cli.cli.options import (
    DEFAULT_EXPERIMENT,
    DEFAULT_WORLD,
    BatchOpt,
    CheckpointEveryOpt,
    EpisodesOpt,
    ExperimentOpt,
    PathEveryOpt,
    SeedOpt,
    TemperatureOpt,
    WeightFieldOpt,
    WeightsOpt,
    WorldArg,
    load,
)
from pathplan_cli.errors import PathplanError


class StopFlag:
    """SIGINT/SIGTERM set a flag; the learning loop stops at the next chunk boundary."""

    def __init__(self) -> None:
        self.requested = False
        self._old: dict[int, Any] = {}

    def __enter__(self) -> StopFlag:
        for sig in (signal.SIGINT, signal.SIGTERM):
            self._old[sig] = signal.signal(sig, self._handle)
        return self

    def _handle(self, signum, frame) -> None:
        if self.requested:  # a second Ctrl-C: give up at once
            raise KeyboardInterrupt
        self.requested = True

    def __exit__(self, *exc) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)

    def __call__(self) -> bool:
        return self.requested


LiveOpt = Annotated[
    bool, typer.Option("--live", help="Stream the run to Foxglove over WebSocket as it learns (docs/live.md).")
]
HostOpt = Annotated[str, typer.Option("--host", help="Address the --live server binds to.")]
LearnForceOpt = Annotated[
    bool,
    typer.Option(
        "--force",
        help="With --out DIR: start over, deleting the run DIR holds (its checkpoint, inputs, log and figures; "
        "each file deleted is named) and replacing figures found there. With or without --out: run even if the "
        "log may not fit the disk or would take over a day.",
    ),
]
PortOpt = Annotated[int, typer.Option("--port", min=0, max=65535, help="Port of the --live server (0: any free one).")]


def _serve(live: bool, host: str, port: int, world):
    """The --live server, bound now (a port in use or a bad host is exit 2), or a no-op without --live."""
    if not live:
        return contextlib.nullcontext(None)
    from pathplan_cli.runlog.live import LiveServer

    server = LiveServer(world() if callable(world) else world, host, port)
    err.print(f"live: {server.url} (Foxglove: Open connection, Foxglove WebSocket)", highlight=False)
    return server


def learn(
    world: WorldArg = DEFAULT_WORLD,
    experiment: ExperimentOpt = DEFAULT_EXPERIMENT,
    episodes: EpisodesOpt = None,
    seed: SeedOpt = None,
    weights: WeightsOpt = None,
    temperature: TemperatureOpt = None,
    batch: BatchOpt = None,
    weight_field: WeightFieldOpt = None,
    out_dir: Annotated[
        Path | None, typer.Option("--out", "-o", help="Run directory (default runs/<time>-<world>).")
    ] = None,
    resume: Annotated[Path | None, typer.Option("--resume", help="Continue the run in this directory.")] = None,
    path_every: PathEveryOpt = 1000,
    no_plots: Annotated[bool, typer.Option("--no-plots", help="Do not render the figures at the end.")] = False,
    checkpoint_every: CheckpointEveryOpt = 50_000,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")] = False,
    force: LearnForceOpt = False,
    live: LiveOpt = False,
    host: HostOpt = "127.0.0.1",
    port: PortOpt = 8765,
) -> None:
    """Learn the weights b_k by REINFORCE (Eq. 16), logging every episode to MCAP."""
    from pathplan_cli.runs import outputs, training
    from pathplan_cli.runs.lock import run_lock
    from pathplan_cli.runs.resume import check_counts, reopen

    options = training.TrainOptions(path_every=path_every, checkpoint_every=checkpoint_every, force=force)
    if resume is not None:
        if weight_field is not None:
            raise PathplanError("--weight-field cannot be given with --resume: a run keeps the weights it started with")
        if any(x is not None for x in (seed, weights, temperature, batch, out_dir)) or world != DEFAULT_WORLD:
            raise PathplanError("--resume takes its world and experiment from the run; only --episodes may change")
        if not resume.is_dir():
            raise PathplanError(f"--resume {resume}: not a run directory")
        with run_lock(resume):
            begin = reopen(resume, episodes)  # the episodes go in the experiment, as for a new run
            with _serve(live, host, port, begin.world) as server:
                _learn(resume, options, no_plots=no_plots, quiet=quiet, begin=begin, live=server)
        return
    w, e = load(
        world,
        experiment,
        weights=weights,
        temperature=temperature,
        seed=seed,
        episodes=episodes,
        batch=batch,
        weight_field=weight_field,
    )
    check_counts(e)
    made, over = [], False
    if out_dir is not None:  # before the probe: a bad --out fails at once
        figures: tuple[str, ...] = ()
        if not no_plots:  # matplotlib is imported only when figures are drawn
            from pathplan_cli.analysis.plots import figure_names

            figures = figure_names(w, e)
        over = outputs.check_new_run_dir(out_dir, force, figures)
        made = outputs.make_run_dir(out_dir)
    disk = next(p for p in [out_dir or Path("runs"), *(out_dir or Path("runs")).absolute().parents] if p.exists())
    try:
        built = training.preflight(w, e, path_every, disk, force)
        server = _serve(live, host, port, w)
    except PathplanError:
        outputs.remove_made(made)  # refused: nothing left behind
        raise
    with server as live_server, run_lock(out_dir) if over else contextlib.nullcontext():
        if over:
            from pathplan_cli.analysis.plots import FIGURES
            from pathplan_cli.runs.rundir import checkpoint_episodes

            done = checkpoint_episodes(out_dir)
            what = "the run" if done is None else f"the run ({done:,} episodes done)"
            gone = outputs.start_over(out_dir, FIGURES)
            err.print(f"--force: deleted {what} in {out_dir} to start over ({', '.join(gone)})", highlight=False)
        run_dir = training.create_run(w, e, out_dir)
        with run_lock(run_dir):
            _learn(run_dir, options, no_plots=no_plots, quiet=quiet, built=built, live=live_server)


def _learn(run_dir: Path, options, *, no_plots: bool, quiet: bool, begin=None, built=None, live=None) -> None:
    """Train in ``run_dir`` with the bar (and ``--live``), then the summary and the figures."""
    from pathplan_cli.cli.progress import Bar
    from pathplan_cli.runs import training
    from pathplan_cli.runs.sinks import Live

    sinks = ([] if live is None else [Live(live)]) + [Bar(quiet)]
    with StopFlag() as stop:
        summary = training.train(run_dir, options, sinks, begin=begin, built=built, should_stop=stop)
    if begin is not None and summary.new_episodes == 0 and summary.finished:
        out.print(
            f"{run_dir} is finished: {summary.episodes:,} of {summary.total:,} episodes",
            highlight=False,
            soft_wrap=True,
        )
        return
    out.print(render.learn_table(run_dir, summary))
    if not no_plots and summary.new_episodes > 0:
        from pathplan_cli.analysis.plots import plot_run

        files = plot_run(run_dir)
        out.print("figures: " + ", ".join(str(f) for f in files))
    if not summary.finished:
        raise typer.Exit(130)
