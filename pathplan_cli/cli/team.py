"""``plan`` and ``evaluate`` on a team world (``robots:``, or interaction terms): docs/multi-robot.md."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pathplan_cli.cli import render
from pathplan_cli.cli.console import emit_json, flat_columns, out
from pathplan_cli.config import Experiment, World
from pathplan_cli.errors import PathplanError


def team_scene(w: World, e: Experiment):
    from pathplan_cli.core.team import TeamScene

    return TeamScene.build(w, e)


def weights_of(e: Experiment, learned, team) -> np.ndarray:
    """The weights to plan with: the initial (3 + m,), or ``learned`` in any shape the team's
    weight selector takes (shared, per robot, per cell of a step field)."""
    b = np.array(e.objective.initial_weights()) if learned is None else np.asarray(learned, float)
    try:
        team.rows(b)
    except ValueError as err:
        raise PathplanError(f"weights {np.round(b, 6).tolist()}: {err}") from None
    return b


def vec(b) -> str:
    """Shared weights as ``(a, b, c)``; per-robot weights as their rows, ``; ``-separated."""
    return "; ".join(render.vec(row) for row in np.atleast_2d(np.asarray(b, float)))


def plan_team(w: World, e: Experiment, learned, deterministic: bool, as_json: bool, plot: Path | None, steps: bool):
    """One team episode, reported per robot and for the team."""
    if steps:
        raise PathplanError("--steps: the per-step table is for one robot; use --json for a team's paths")
    from pathplan_cli.learn.team_metrics import checked_team_rollout as checked

    team = team_scene(w, e)
    b = weights_of(e, learned, team)
    T, s = e.policy.temperature, e.learning.seed
    uniforms = None if deterministic else np.random.default_rng(s).random(team.draws)
    ep = checked(team, e, b, uniforms)
    mode = "deterministic" if deterministic else f"T = {T:g}, seed {s}"
    if plot is not None:
        from pathplan_cli.analysis.team_plots import plot_team_episode
        from pathplan_cli.runs.outputs import write_via_tmp

        write_via_tmp(plot, lambda tmp: plot_team_episode(w, ep, tmp, title=f"{w.name}: b = {vec(b)}, {mode}"))
    doc = ep.summary()
    if as_json:
        doc.update(
            world=w.name,
            terms=list(team.term_names),
            mode="deterministic" if deterministic else "stochastic",
            temperature=None if deterministic else T,
            seed=None if deterministic else s,
        )
        emit_json(doc)
        return
    after = [("plot", str(plot))] if plot is not None else []
    terms = ", ".join(team.term_names)
    out.print(
        render.team_table(
            f"plan: {w.name} ({team.size} robots) - {mode}",
            doc,
            e.reward.team,
            [(f"weights b ({terms})", vec(b))],
            after,
        )
    )


def evaluate_team(w: World, e: Experiment, learned, episodes: int, seed: int, as_json: bool) -> None:
    """The deterministic team path and the stochastic team's metrics at the initial (and learned) weights."""
    from pathplan_cli.learn.runner import runner_for
    from pathplan_cli.learn.team_metrics import checked_team_rollout as checked
    from pathplan_cli.learn.team_metrics import describe_team, team_summary

    team = team_scene(w, e)
    runner, note = runner_for(team, e)
    if note:
        out.print(f"[yellow]note:[/] {note}")
    columns = {"initial": weights_of(e, None, team)}
    if learned is not None:
        columns["learned"] = weights_of(e, learned, team)
    doc = {
        "world": w.name,
        "robots": list(team.names),
        "terms": list(team.term_names),
        "episodes": episodes,
        "seed": seed,
    }
    for name, b in columns.items():
        det = describe_team(checked(team, e, b, None))
        doc[name] = {"weights": b.tolist(), "deterministic": det,
                     "stochastic": team_summary(team, e, b, episodes, seed, runner)}  # fmt: skip
    doc["lower_bound"] = lower_bounds(w)
    if as_json:
        emit_json(flat_columns(doc, columns))
        return
    title = f"evaluate: {w.name}, {team.size} robots, {episodes:,} stochastic episodes at T = {e.policy.temperature:g}, seed {seed}"
    out.print(team_table(doc, list(columns), e, title))


def lower_bounds(w: World) -> dict:
    """Each robot's fewest steps to arrive alone on the candidate lattice, and the makespan's bound (their max)."""
    from pathplan_cli.worldgen.lattice import arrival_bound

    robots = [arrival_bound(w, k) for k in range(len(w.team))]
    return {"robots": robots, "makespan": None if None in robots else max(robots)}


def team_table(doc: dict, columns: list[str], e: Experiment, title: str):
    """``evaluate``'s table of a team: one column per weight vector (or planner)."""
    from rich.table import Table

    t = Table(title=title)
    t.add_column("metric")
    for name in columns:
        t.add_column(name, justify="right")
    t.add_row("weights b", *(vec(doc[n]["weights"]) if doc[n]["weights"] is not None else "none" for n in columns))
    keys = ["success_rate", "robot_robot_collision_rate", "robot_obstacle_collision_rate", "all_arrived_rate",
            "makespan", "sum_of_arrival_times", "min_inter_robot_distance", "max_inter_robot_distance", "R"]  # fmt: skip
    for k in keys:
        label = render.team_R(e.reward.team) if k == "R" else k.replace("_", " ")
        t.add_row(label, *(render.fmt(doc[n]["stochastic"][k], 3) for n in columns))
    bound = doc["lower_bound"]["makespan"]
    t.add_row(
        "makespan lower bound (lattice, each alone)", *[str(bound if bound is not None else "none")] * len(columns)
    )
    for k in ("arrived", "makespan", "robot_robot_collisions", "robot_obstacle_collisions", "min_inter_robot_distance"):
        t.add_row(
            f"deterministic: {k.replace('_', ' ')}",
            *(
                str(render.fmt(doc[n]["deterministic"][k], 2))
                if isinstance(doc[n]["deterministic"][k], float)
                else str(doc[n]["deterministic"][k])
                for n in columns
            ),
        )
    return t
