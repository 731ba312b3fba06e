"""The team studies of docs/multi-robot.md, read from finished sweeps of ``experiments/sweeps/team*.yaml``.

Per run: the team's metrics at the initial and at the learned weights over ``n_eval`` stochastic
episodes with evaluation seed 1000 + the run's seed, the deterministic paths before and after, and
the learning curve from the log; then the Markdown tables (mean ± sd over seeds) and the figures.
:func:`outcomes` splits the evaluation episodes by outcome. Nothing is printed.

A point of a ``planner: orca`` sweep is its own case, :data:`ORCA`: no weights, so its "before" and
"after" are the same ORCA evaluation (same episodes, same seed) and its deterministic path ORCA's unperturbed.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pathplan_cli.analysis.sweep_report import finished_rows
from pathplan_cli.baselines.orca import RUN_FILE, Orca
from pathplan_cli.errors import PathplanError

EVAL_SEED = 1000
"""The evaluation episodes of a run of seed ``s`` are seeded ``EVAL_SEED + s``."""
METRICS = [
    ("success_rate", "success"),
    ("robot_robot_collision_rate", "robot-robot coll."),
    ("robot_obstacle_collision_rate", "robot-obstacle coll."),
    ("all_arrived_rate", "all arrive"),
    ("makespan", "makespan"),
    ("sum_of_arrival_times", "sum of arrivals"),
    ("min_inter_robot_distance", "min distance"),
    ("max_inter_robot_distance", "max distance"),
    ("R", "R"),
]
CLASSES = ("success", "arrive, robot-robot hit", "arrive, obstacle hit", "not all arrive")
ORCA = "ORCA (no learning)"
"""The case of a ``planner: orca`` sweep's runs."""


def is_orca(run_dir: Path) -> bool:
    """``run_dir`` holds a sweep's ORCA evaluation, not a learned run."""
    return (run_dir / RUN_FILE).is_file()


def run_dirs(out: Path) -> list[Path]:
    """The run directories of the finished sweep in ``out``, in its order."""
    rows = finished_rows(out)
    return [Path(r["run_dir"]) if Path(r["run_dir"]).is_dir() else out / r["name"] for r in rows]


def case(exp) -> str:
    """What a run's experiment is, for the tables: its name, its terms between robots, its variant."""
    o = exp.objective
    terms = ", ".join(name for name, _ in o.interaction_terms()) or "none (control)"
    extra = []
    if o.weight_field is not None and o.weight_field.kind == "robot":
        extra.append("per-robot weights")
    if exp.learning.clip_weights:
        extra.append("clip_weights")
    return f"experiment {exp.name}, interaction: {terms}" + "".join(f", {x}" for x in extra)


def _inputs(run_dir: Path):
    from pathplan_cli import config

    return config.load_world(run_dir / "world.yaml"), config.load_experiment(run_dir / "experiment.yaml")


def _weights(run_dir: Path) -> tuple[np.ndarray, np.ndarray, float | None]:
    import json

    from pathplan_cli.core.field import flat

    wj = json.loads((run_dir / "weights.json").read_text())
    learned = flat(wj["field"]) if "field" in wj else np.asarray(wj["final"], float)
    return np.asarray(wj["initial"], float), learned, wj.get("wall_seconds")


def trace(run_dir: Path, window: int) -> list[dict]:
    """The learning curve from the log: per window of ``window`` episodes, the mean R, the rate of
    episodes with a collision (robot-robot or with an obstacle: the log keeps their count), the
    all-arrived rate, and the weights at the window's end."""
    from pathplan_cli.runlog import read_log

    log = read_log(run_dir)
    present = [("rep", "att").index(name) for name, _ in log.experiment.objective.interaction_terms()]
    orca = is_orca(run_dir)
    rows = []
    for start in range(0, len(log), window):
        s = slice(start, start + window)
        rows.append(
            {
                "episode": int(min(start + window, len(log))),
                "R": float(log.R[s].mean()),
                "collision": float((log.n_collisions[s] > 0).mean()),
                "all_arrived": float(log.arrived[s].mean()),
                "b": [] if orca else [*log.b_after[s][-1].tolist(), *log.interaction_b_after[s][-1][present].tolist()],
            }
        )
    return rows


def evaluation(run_dir: Path, n_eval: int):
    """A learned team run's ``(team, b_initial, b_learned, learn seconds, before, after)``: the team's
    metrics at the initial and the learned weights over ``n_eval`` stochastic episodes, seed
    ``EVAL_SEED + seed``."""
    from pathplan_cli.core.team import TeamScene
    from pathplan_cli.learn.runner import runner_for
    from pathplan_cli.learn.team_metrics import team_episodes, team_stats

    world, exp = _inputs(run_dir)
    team = TeamScene.build(world, exp)
    runner, _ = runner_for(team, exp)
    b0, b, wall = _weights(run_dir)
    b0 = np.tile(b0, (b.shape[0], 1)) if b.ndim == 2 else b0
    seed = EVAL_SEED + exp.learning.seed
    before = team_stats(team_episodes(team, exp, b0, n_eval, seed, runner))
    after = team_stats(team_episodes(team, exp, b, n_eval, seed, runner))
    return team, b0, b, wall, before, after


def score(run_dir: Path, n_eval: int, window: int = 100_000) -> dict:
    """One run: the record of docs/team-results.json."""
    from pathplan_cli.core.team import is_team, team_rollout
    from pathplan_cli.learn.team_metrics import describe_team

    world, exp = _inputs(run_dir)
    if not is_team(world, exp):
        raise PathplanError(f"{run_dir}: a run of one robot, not of a team (a sweep of a team*.yaml spec)")
    if is_orca(run_dir):
        return _score_orca(run_dir, world, exp, n_eval, window)
    team, b0, b, wall, before, after = evaluation(run_dir, n_eval)
    seed = exp.learning.seed
    det0 = team_rollout(team, b0, exp.policy.temperature, exp.reward)
    det1 = team_rollout(team, b, exp.policy.temperature, exp.reward)
    return {
        "case": case(exp),
        "world": world.name,
        "seed": seed,
        "robots": [r.name for r in world.team],
        "run_dir": str(run_dir),
        "terms": list(team.term_names),
        "b_initial": b0.tolist(),
        "b_learned": b.tolist(),
        "before": before,
        "after": after,
        "deterministic_before": describe_team(det0),
        "deterministic_after": describe_team(det1),
        "learn_seconds": wall,
        "episodes": exp.learning.episodes,
        "trace": trace(run_dir, window),
    }


def _score_orca(run_dir: Path, world, exp, n_eval: int, window: int) -> dict:
    """:func:`score` of an ORCA point: one evaluation (seed 1000 + seed) as both "before" and "after"."""
    import json

    from pathplan_cli.learn.team_metrics import describe_team, team_episodes, team_stats

    orca = Orca(world, exp)
    b = np.array(exp.objective.initial_weights())  # ignored by ORCA
    stats = team_stats(team_episodes(orca.planning, exp, b, n_eval, EVAL_SEED + exp.learning.seed, orca))
    det = describe_team(orca.episode(None))
    done = json.loads((run_dir / RUN_FILE).read_text())
    return {
        "case": ORCA, "world": world.name, "seed": exp.learning.seed, "robots": [r.name for r in world.team],
        "run_dir": str(run_dir), "terms": list(orca.planning.term_names), "b_initial": [], "b_learned": [],
        "before": stats, "after": stats, "deterministic_before": det, "deterministic_after": det,
        "learn_seconds": None, "episodes": done["episodes"], "trace": trace(run_dir, window),
    }  # fmt: skip


def _cell(values: list) -> str:
    v = [x for x in values if x is not None]
    if not v:
        return "-"
    if len(v) < len(values):
        return f"{np.mean(v):.2f} ({len(v)} of {len(values)} seeds)"
    return f"{np.mean(v):.2f} ± {np.std(v, ddof=1):.2f}" if len(v) > 1 else f"{v[0]:.2f}"


def _show(d: dict) -> str:
    arr = "all arrive" if d["arrived"] else f"{sum(d['robot_arrived'])} of {len(d['robot_arrived'])} arrive"
    return (
        f"{arr}, makespan {d['makespan']}, robot-robot collisions {d['robot_robot_collisions']}, "
        f"min distance {d['min_inter_robot_distance']:.2f}"
    )


def tables(results: list[dict]) -> str:
    """One table per (world, case): each metric before and after learning, mean ± sd over seeds."""
    lines = []
    for world, c in dict.fromkeys((r["world"], r["case"]) for r in results):
        rows = sorted((r for r in results if r["world"] == world and r["case"] == c), key=lambda r: r["seed"])
        what = "ORCA episodes logged" if c == ORCA else "learning episodes"
        lines.append(
            f"**{world}**, {c}; terms {', '.join(rows[0]['terms'])}; "
            f"{rows[0]['episodes']:,} {what}, {len(rows)} seeds\n"
        )
        lines += ["| metric | before learning | after learning |", "| --- | --- | --- |"]
        for key, label in METRICS:
            lines.append(
                f"| {label} | {_cell([r['before'][key] for r in rows])} | {_cell([r['after'][key] for r in rows])} |"
            )
        if c != ORCA:
            b = np.array([np.ravel(r["b_learned"]) for r in rows])
            sd = b.std(0, ddof=1) if len(rows) > 1 else np.zeros(b.shape[1])
            lines.append(
                f"| learned b | {', '.join(f'{x:.2f}' for x in np.ravel(rows[0]['b_initial']))} | "
                + ", ".join(f"{m:.2f} ± {s:.2f}" for m, s in zip(b.mean(0), sd))
                + " |"
            )
        r0 = rows[0]
        lines.append(
            f"| deterministic path (seed {r0['seed']}) | {_show(r0['deterministic_before'])} "
            f"| {_show(r0['deterministic_after'])} |"
        )
        lines.append("")
    return "\n".join(lines)


def figure_files(run_dirs: list[Path], docs: Path, suffix: str = "") -> list[Path]:
    """The files :func:`figures` writes for these runs (an ORCA world's: ``team_<world>_orca.png``)."""
    names = dict.fromkeys((_inputs(d)[0].name.removeprefix("team_"), is_orca(d)) for d in run_dirs)
    tags = ("learned",) if suffix else ("initial", "learned")
    out = [docs / f"team_{n}_orca.png" for n, orca in names if orca]
    return out + [docs / f"team_{n}{f'_{suffix}' if suffix else ''}_{t}.png" for n, o in names if not o for t in tags]


def figures(results: list[dict], docs: Path, suffix: str = "") -> list[Path]:
    """The deterministic paths of each world's first run at the initial weights (without ``suffix``
    only) and at the learned ones -> ``docs/team_<world>[_suffix]_{initial,learned}.png``; ORCA's
    unperturbed path -> ``docs/team_<world>_orca.png``."""
    from pathplan_cli.analysis.team_plots import plot_team_episode
    from pathplan_cli.core.team import TeamScene, team_rollout

    made = []
    docs.mkdir(parents=True, exist_ok=True)
    for world_name, orca in dict.fromkeys((r["world"], r["case"] == ORCA) for r in results):
        r = min(
            (r for r in results if r["world"] == world_name and (r["case"] == ORCA) == orca), key=lambda r: r["seed"]
        )
        world, exp = _inputs(Path(r["run_dir"]))
        if orca:
            ep = Orca(world, exp).episode(None)
            path = docs / f"team_{world.name.removeprefix('team_')}_orca.png"
            made.append(plot_team_episode(world, ep, path, f"{world.name}, ORCA, unperturbed"))
            continue
        team = TeamScene.build(world, exp)
        short = world.name.removeprefix("team_") + (f"_{suffix}" if suffix else "")
        for tag, b in (("initial", np.asarray(r["b_initial"])), ("learned", np.asarray(r["b_learned"]))):
            if suffix and tag == "initial":
                continue  # the same as the shared weights' figure
            ep = team_rollout(team, b, exp.policy.temperature, exp.reward)
            rows = [np.ravel(b)] if b.ndim == 1 else list(b)
            shown = "; ".join("(" + ", ".join(f"{x:.2f}" for x in row) + ")" for row in rows)
            title = f"{world.name}, {exp.name}, deterministic, {tag} b = {shown}"
            made.append(plot_team_episode(world, ep, docs / f"team_{short}_{tag}.png", title))
    return made


def outcomes(results: list[dict], n_eval: int, b3: list[float] = ()) -> str:
    """What a team's reward pays for each outcome: each run's evaluation episodes at its initial and
    learned weights (and the learned ones with b3 set to each of ``b3``), split into
    :data:`CLASSES`; each class's share and mean team R. A Markdown table."""
    from pathplan_cli.core.team import TeamScene
    from pathplan_cli.learn.runner import runner_for
    from pathplan_cli.learn.team_metrics import team_episodes

    lines = [
        "| world | seed | weights | " + " | ".join(f"{c}: share, mean R" for c in CLASSES) + " |",
        "| --- | --- | --- |" + " --- |" * len(CLASSES),
    ]
    for r in results:
        world, exp = _inputs(Path(r["run_dir"]))
        if r["case"] == ORCA:  # no weights: ORCA's one evaluation
            runner = Orca(world, exp)
            team = runner.planning
            runs = [("ORCA", np.array(exp.objective.initial_weights()))]
        else:
            team = TeamScene.build(world, exp)
            runner, _ = runner_for(team, exp)
            runs = [("initial", np.asarray(r["b_initial"], float)), ("learned", np.asarray(r["b_learned"], float))]
        if r["case"] != ORCA and runs[1][1].ndim == 1:  # shared weights: the what-ifs too
            runs += [(f"learned, b3 = {x:g}", np.r_[runs[1][1][:2], x, runs[1][1][3:]]) for x in b3]
        for tag, weights in runs:
            rows = team_episodes(team, exp, weights, n_eval, EVAL_SEED + r["seed"], runner)
            arrived, rr, ro = rows["arrived"], rows["rr"], rows["ro"]
            masks = (arrived & ~rr & ~ro, arrived & rr, arrived & ~rr & ro, ~arrived)
            cells = [f"{m.mean():.2f}, {rows['R'][m].mean():.2f}" if m.any() else "0.00, -" for m in masks]
            b = "" if r["case"] == ORCA else " (" + ", ".join(f"{x:.2f}" for x in np.ravel(weights)) + ")"
            lines.append(f"| {r['world']} | {r['seed']} | {tag}{b} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
