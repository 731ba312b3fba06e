"""``pathplan evaluate``, ``plot`` and ``replay``: score fixed weights, draw a run, read its log."""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer

from pathplan_cli import config
from pathplan_cli.cli import render
from pathplan_cli.cli.console import emit_json, flat_columns, note, out, warn
from pathplan_cli.cli.options import (
    DEFAULT_EXPERIMENT,
    DEFAULT_WORLD,
    ExperimentOpt,
    JsonOpt,
    RunArg,
    SeedOpt,
    TemperatureOpt,
    WeightFieldOpt,
    WeightsOpt,
    WindowOpt,
    WorldArg,
    load,
)
from pathplan_cli.cli.outputs import force_option, target
from pathplan_cli.config.limits import MAX_EVALUATE_EPISODES
from pathplan_cli.errors import PathplanError


class Planner(StrEnum):
    paper = "paper"
    orca = "orca"


ReplayForceOpt = force_option("Replace an existing --gif or --export-csv file.")
PlotForceOpt = force_option("Replace the figures the run directory already holds.")


def evaluate(
    world: WorldArg = DEFAULT_WORLD,
    experiment: ExperimentOpt = DEFAULT_EXPERIMENT,
    weights: WeightsOpt = None,
    from_run: Annotated[
        Path | None, typer.Option("--from", help="Evaluate a run's initial and learned weights.")
    ] = None,
    episodes: Annotated[
        int,
        typer.Option(
            "--episodes",
            "-n",
            min=2,
            max=MAX_EVALUATE_EPISODES,
            help="Stochastic episodes per weight vector (2 to 10^8, docs/limits.md).",
        ),
    ] = 10_000,
    seed: SeedOpt = None,
    temperature: TemperatureOpt = None,
    weight_field: WeightFieldOpt = None,
    as_json: JsonOpt = False,
    planner: Annotated[
        Planner,
        typer.Option(
            "--planner",
            help="paper: the paper's planner; orca: ORCA (the optional extra baselines: docs/multi-robot.md).",
        ),
    ] = Planner.paper,
    out_dir: Annotated[
        Path | None, typer.Option("--out", "-o", help="--planner orca: log every episode to this new run directory.")
    ] = None,
) -> None:
    """The deterministic path and the stochastic policy's statistics for fixed weights (or ORCA's)."""
    from pathplan_cli.core.objective import Scene
    from pathplan_cli.learn import evaluate as ev
    from pathplan_cli.learn.runner import runner_for
    from pathplan_cli.runs import rundir

    if planner is Planner.orca:
        if from_run is not None or weights is not None or weight_field is not None:
            raise PathplanError("--planner orca has no weights: --from, --weights and --weight-field are the paper's")
        from pathplan_cli.cli.baseline import evaluate_orca

        w, e = load(world, experiment, seed=seed)
        return evaluate_orca(w, e, episodes, e.learning.seed, out_dir, as_json)
    if out_dir is not None:
        raise PathplanError("--out: only --planner orca logs its episodes (the paper's planner: pathplan learn)")
    if from_run is not None:
        if weights is not None or weight_field is not None:
            raise PathplanError("--weights and --weight-field exclude --from (the run has its own)")
        w, e = rundir.load_inputs(from_run)
        e = config.with_overrides(e, seed=seed, temperature=temperature)
        wj = rundir.load_weights(from_run)
        columns = {"initial": wj["initial"], "learned": rundir.learned_weights(wj)}  # a field's every cell
    else:
        w, e = load(world, experiment, weights=weights, seed=seed, temperature=temperature, weight_field=weight_field)
        columns = {"weights": list(e.objective.weights)}
    from pathplan_cli.core.team import is_team

    if is_team(w, e):  # several robots: the multi-robot metrics (docs/multi-robot.md)
        from pathplan_cli.cli.team import evaluate_team

        return evaluate_team(w, e, columns.get("learned"), episodes, e.learning.seed, as_json)
    from pathplan_cli.worldgen.lattice import arrival_bound

    scene = Scene.build(w, e)
    runner, why = runner_for(scene, e)
    if why:
        note(why)
    from pathplan_cli.runs.training import reported_row

    row, shown = reported_row(w, e)  # a field: the row shown as its weights (weights.json's ``final``)
    result: dict[str, Any] = {"world": w.name, "temperature": e.policy.temperature, "episodes": episodes}
    result["lower_bound"] = arrival_bound(w)  # the fewest steps to arrive without a collision
    for name, b in columns.items():
        det = ev.describe(ev.deterministic(scene, e, np.array(b)))
        sto = ev.stochastic(scene, e, np.array(b), episodes, e.learning.seed, runner=runner)
        b = np.asarray(b, float)
        result[name] = {"weights": (b if b.ndim == 1 else b[row]).tolist(), "deterministic": det, "stochastic": sto}
        if b.ndim == 2:
            result[name]["field"] = np.reshape(b, (*scene.cells, 3)).tolist()
    if as_json:
        emit_json(flat_columns(result, columns))
        return
    table = render.evaluate_table(result, list(columns))
    if "field" in result.get("learned", {}):
        table.caption = f"learned: weights b of the {shown}; its paths and statistics use every cell's weights"
    out.print(table)


def plot(run_dir: RunArg, window: WindowOpt = 10_000, force: PlotForceOpt = False) -> None:
    """The paper's Figs. 3-6 as PNGs in the run directory, drawn from the log alone."""
    from pathplan_cli.analysis.plots import figure_names, plot_run
    from pathplan_cli.runlog import read_log
    from pathplan_cli.runs.rundir import checkpoint_episodes

    log = read_log(run_dir, expect=checkpoint_episodes(run_dir))
    for msg in log.notes:
        warn(msg)
    out_dir = run_dir if run_dir.is_dir() else run_dir.parent
    for name in figure_names(log.world, log.experiment):  # all checked before the first is drawn
        target(out_dir / name, "plot:", ".png", force)
    for f in plot_run(run_dir, window, log=log):
        out.print(str(f))


def replay(
    run_dir: RunArg,
    episode: Annotated[int | None, typer.Option("--episode", "-k", min=0, help="Show this episode in full.")] = None,
    gif: Annotated[Path | None, typer.Option("--gif", help="Animate the episode (default: the last) to a GIF.")] = None,
    export_csv: Annotated[Path | None, typer.Option("--export-csv", help="Write per-episode scalars to CSV.")] = None,
    window: WindowOpt = 10_000,
    as_json: JsonOpt = False,
    force: ReplayForceOpt = False,
) -> None:
    """Read a run's MCAP log: a summary, one episode, a GIF of it, or a CSV."""
    from pathplan_cli.analysis import replay as rp
    from pathplan_cli.runlog import read_log
    from pathplan_cli.runs.outputs import write_via_tmp

    gif = target(gif, "--gif", ".gif", force)
    export_csv = target(export_csv, "--export-csv", ".csv", force)
    from pathplan_cli.runs.rundir import checkpoint_episodes

    log = read_log(run_dir, expect=checkpoint_episodes(run_dir))
    for msg in log.notes:
        warn(msg)
    summ = rp.summary(log, window, points=30)
    k = episode if episode is not None else (summ["last"] if gif is not None else None)
    ep = log.episode(k) if k is not None else None
    if gif is not None:
        write_via_tmp(gif, lambda tmp: rp.episode_gif(log, k, tmp))
    if export_csv is not None:
        write_via_tmp(export_csv, lambda tmp: rp.export_csv(log, tmp))
    if as_json:
        emit_json({"summary": summ, "episode": ep})
        return
    after = []
    if gif is not None:
        after.append(("gif", f"{gif} (episode {k})"))
    if export_csv is not None:
        after.append(("csv", str(export_csv)))
    from pathplan_cli.runs.training import reported_row

    shown = reported_row(log.world, log.experiment)[1]  # a weight field: which cell the log's b is
    out.print(render.replay_table(f"replay: {run_dir}", summ, rp.sparkline(summ["curve"], 0.0, 10.0), after, shown))
    if ep is not None:
        interaction = [name for name, _ in log.experiment.objective.interaction_terms()]
        for table in render.logged_episode_tables(k, ep, interaction, log.experiment.reward.team):
            out.print(table)
