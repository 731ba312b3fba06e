"""``pathplan plan``: one planned episode."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from pathplan_cli.cli import render
from pathplan_cli.cli.console import emit_json, out
from pathplan_cli.cli.options import (
    DEFAULT_EXPERIMENT,
    DEFAULT_WORLD,
    ExperimentOpt,
    JsonOpt,
    SeedOpt,
    TemperatureOpt,
    WeightFieldOpt,
    WeightsOpt,
    WorldArg,
    load,
)
from pathplan_cli.cli.outputs import force_option, target
from pathplan_cli.errors import PathplanError

PlotForceOpt = force_option("Replace an existing --plot file.")


def plan(
    world: WorldArg = DEFAULT_WORLD,
    experiment: ExperimentOpt = DEFAULT_EXPERIMENT,
    deterministic: Annotated[
        bool, typer.Option("--deterministic", "-d", help="argmin at every step (T -> 0), as the paper's Figs. 5-6.")
    ] = False,
    temperature: TemperatureOpt = None,
    weights: WeightsOpt = None,
    seed: SeedOpt = None,
    as_json: JsonOpt = False,
    plot: Annotated[Path | None, typer.Option("--plot", help="Draw the world and the path to this PNG.")] = None,
    steps: Annotated[bool, typer.Option("--steps", help="Add a per-step table of the objective's terms.")] = False,
    weight_field: WeightFieldOpt = None,
    from_run: Annotated[
        Path | None, typer.Option("--from", help="Plan with a run's learned weights (or weight field).")
    ] = None,
    force: PlotForceOpt = False,
) -> None:
    """Plan one episode (stochastic at T by default) and report it."""
    from pathplan_cli.core.objective import Scene
    from pathplan_cli.learn.evaluate import checked_rollout

    if deterministic and temperature is not None:
        raise PathplanError("--deterministic and --temperature exclude each other")
    plot = target(plot, "--plot", ".png", force)
    if from_run is not None:
        w, e, learned = run_weights(from_run, weights, weight_field, world, experiment, temperature, seed)
    else:
        w, e = load(world, experiment, weights=weights, temperature=temperature, seed=seed, weight_field=weight_field)
        learned = None
    from pathplan_cli.core.team import is_team

    if is_team(w, e):
        from pathplan_cli.cli.team import plan_team

        return plan_team(w, e, learned, deterministic, as_json, plot, steps)
    T, s = e.policy.temperature, e.learning.seed
    scene = Scene.build(w, e)
    b = np.array(e.objective.weights) if learned is None else learned
    uniforms = None if deterministic else np.random.default_rng(s).random(scene.max_steps)
    ep = checked_rollout(scene, e, b, uniforms)
    if plot is not None:
        from pathplan_cli.analysis.plots import plot_episode

        mode = "deterministic" if deterministic else f"T = {T:g}, seed {s}"
        from pathplan_cli.runs.outputs import write_via_tmp

        title = f"{w.name}: b = {render.vec(b) if b.ndim == 1 else 'learned field'}, {mode}"
        write_via_tmp(plot, lambda tmp: plot_episode(w, ep, tmp, title=title))
    doc = ep.summary()
    if as_json:
        doc.update(
            world=w.name,
            mode="deterministic" if deterministic else "stochastic",
            temperature=None if deterministic else T,
            seed=None if deterministic else s,
        )
        if steps:
            doc["steps_table"] = step_rows(ep)
        emit_json(doc)
        return
    mode = "deterministic (argmin)" if deterministic else f"stochastic, T = {T:g}, seed {s}"
    after = [("plot", str(plot))] if plot is not None else []
    shown = render.vec(b) if b.ndim == 1 else f"field of {scene.cells[0]} x {scene.cells[1]} cells from {from_run}"
    out.print(render.episode_table(f"plan: {w.name} - {mode}", doc, [("weights b", shown)], after))
    if steps:
        out.print(render.steps_table(step_rows(ep), T))


def run_weights(run_dir: Path, weights, weight_field, world, experiment, temperature, seed):
    """``(world, experiment, b)`` of a run: its inputs and learned weights, (3,) or a field's (C, 3)."""
    from pathplan_cli import config
    from pathplan_cli.cli.options import DEFAULT_WORLD
    from pathplan_cli.core.field import flat
    from pathplan_cli.runs import rundir

    if weights is not None or weight_field is not None or world != DEFAULT_WORLD or experiment != DEFAULT_EXPERIMENT:
        raise PathplanError("--from takes the world, experiment and weights from the run")
    w, e = rundir.load_inputs(run_dir)
    e = config.with_overrides(e, temperature=temperature, seed=seed)
    wj = rundir.load_weights(run_dir)
    return w, e, flat(wj["field"]) if "field" in wj else np.array(wj["final"], float)


def step_rows(ep) -> list[dict]:
    """Per step ``t = 1..N`` of an ``Episode``, JSON-ready: the move ``r_{t-1} -> r_t``
    (``position`` = r_{t-1}, where it was chosen; ``velocity`` = v_{t-1}; ``reached`` = r_t),
    its terms and the best alternative; ``collision`` as the summary's collision times ``t``."""
    coll = set(ep.collision_steps)
    return [
        {
            "t": t + 1,
            "position": ep.positions[t].tolist(),
            "velocity": ep.velocities[t].tolist(),
            "reached": ep.positions[t + 1].tolist(),
            "E_goal": float(ep.terms[t, 0]),
            "E_smth": float(ep.terms[t, 1]),
            "E_clsn": float(ep.terms[t, 2]),
            "E_v": float(ep.energy[t]),
            "alt_velocity": ep.alt_velocity[t].tolist(),
            "alt_terms": ep.alt_terms[t].tolist(),
            "alt_E_v": float(ep.alt_energy[t]),
            "pi": float(ep.prob[t]),
            "collision": (t + 1) in coll,
        }
        for t in range(ep.steps)
    ]
