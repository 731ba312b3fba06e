"""``pathplan bench``: the speed of the compiled loop and of a full learning run."""

from __future__ import annotations

import os
from typing import Annotated

import typer

from pathplan_cli.cli import render
from pathplan_cli.cli.console import emit_json, err, note, out
from pathplan_cli.cli.options import (
    DEFAULT_EXPERIMENT,
    DEFAULT_WORLD,
    ExperimentOpt,
    JsonOpt,
    WeightFieldOpt,
    WorldArg,
    load,
)


def bench(
    world: WorldArg = DEFAULT_WORLD,
    experiment: ExperimentOpt = DEFAULT_EXPERIMENT,
    episodes: Annotated[
        int, typer.Option("--episodes", "-n", min=1, help="Episodes per timed repeat of the loop.")
    ] = 20_000,
    repeats: Annotated[int, typer.Option("--repeats", "-r", min=1, help="Timed repeats (the best is reported).")] = 5,
    pipeline: Annotated[
        int,
        typer.Option(
            "--pipeline", min=0, help="Episodes of a full `learn` run (loop + MCAP log + checkpoints); 0 = skip."
        ),
    ] = 100_000,
    weight_field: WeightFieldOpt = None,
    as_json: JsonOpt = False,
) -> None:
    """Speed of the compiled learning loop and of a full learning run with its log (a team's too)."""
    from pathplan_cli.runs.bench import bench_learn, bench_pipeline

    w, e = load(world, experiment, weight_field=weight_field)
    with err.status("timing the compiled loop ..."):
        loop = bench_learn(w, e, episodes, repeats)
    if loop["runner_note"]:
        note(loop["runner_note"])
    full = None
    if pipeline:
        with err.status(f"timing a {pipeline:,}-episode learning run with its MCAP log ..."):
            full = bench_pipeline(w, e, pipeline)
    if as_json:
        emit_json({"loop": loop, "pipeline": full})
        return
    out.print(render.bench_table(loop, full, os.cpu_count()))
