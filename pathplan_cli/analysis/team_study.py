"""The team study of docs/multi-robot.md: every configuration of the planner, and ORCA, on each world.

One *row* per (world, configuration, seed): the team's metrics (``learn.team_metrics``) over
``n_eval`` stochastic episodes with evaluation seed ``EVAL_SEED + seed``, from

* learned runs (finished sweeps, :func:`pathplan_cli.analysis.team_report.evaluation`): the learned
  weights as the configuration the run's experiment names, and the initial weights as "untuned";
* tunes (``pathplan tune`` directories): the returned weights, as "tuned by <method>";
* ORCA evaluations: their records as they are.

:func:`table` is one Markdown table per world, :func:`figure` one panel per world. Nothing is printed.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from pathplan_cli.analysis.team_report import EVAL_SEED
from pathplan_cli.errors import PathplanError

COLUMNS = [
    ("success_rate", "success"),
    ("robot_robot_collision_rate", "robot-robot contacts"),
    ("robot_obstacle_collision_rate", "robot-obstacle contacts"),
    ("makespan", "makespan"),
    ("min_inter_robot_distance", "min distance"),
]
ORCA = "ORCA (pyrvo)"
GOAL = {"success_rate": 0.95, "robot_robot_collision_rate": 0.01}
"""Issue 22's goal: success >= 0.95 and robot-robot contacts <= 1 % of episodes."""


def label(exp) -> str:
    """The configuration an experiment is: the paper's rule, or its variants by name."""
    rep = dict(exp.objective.interaction_terms()).get("rep")
    parts = []
    if exp.reward.team == "goal":
        parts.append("team-goal reward")
    if _terms(exp) == "predictive repulsion":
        parts.append("predictive repulsion")
    if rep is None:
        parts.append("no repulsion")
    if exp.objective.weight_field is not None and exp.objective.weight_field.kind == "robot":
        parts.append("per-robot weights")
    if exp.learning.clip_weights:
        parts.append("clipped")
    return ", ".join(parts) if parts else "the paper's rule"


def _terms(exp) -> str:
    """What fixed weights plan with: the paper's terms, or the predictive repulsion."""
    rep = dict(exp.objective.interaction_terms()).get("rep")
    return "predictive repulsion" if rep is not None and rep.predict else "the paper's terms"


def learned_rows(run_dirs: list[Path], n_eval: int) -> list[dict]:
    """Rows of learned team runs (``team_report.evaluation``), and "untuned" rows from their initial
    weights: one per term matrix (with or without the predictive repulsion; the reward and clipping
    do not change what fixed weights do), from the first run that has it."""
    from pathplan_cli import config
    from pathplan_cli.analysis.team_report import evaluation
    from pathplan_cli.core.team import is_team

    rows, seen = [], set()
    for d in run_dirs:
        world, exp = config.load_world(d / "world.yaml"), config.load_experiment(d / "experiment.yaml")
        if not is_team(world, exp):
            raise PathplanError(f"{d}: a run of one robot, not of a team")
        _, _, b, _, before, after = evaluation(d, n_eval)
        common = {"world": world.name, "seed": exp.learning.seed}
        if (world.name, _terms(exp), exp.learning.seed) not in seen:
            seen.add((world.name, _terms(exp), exp.learning.seed))
            rows.append({**common, "config": f"untuned: {_terms(exp)}", "metrics": before, "episodes": 0})
        rows.append(
            {
                **common,
                "config": f"learned: {label(exp)}",
                "metrics": after,
                "episodes": exp.learning.episodes,
                "weights": b.tolist(),
            }
        )
    return rows


def orca_row(run_dir: Path) -> dict:
    """The row of a ``planner: orca`` sweep point: its own evaluation (``after.json``, the sweep's episodes
    and seed), not re-run."""
    from pathplan_cli import config

    exp = config.load_experiment(run_dir / "experiment.yaml")
    world = config.load_world(run_dir / "world.yaml")
    doc = json.loads((run_dir / "after.json").read_text())
    return {"world": world.name, "config": ORCA, "seed": exp.learning.seed, "episodes": 0, "metrics": doc["team"]}


def tune_rows(root: Path, n_eval: int) -> list[dict]:
    """Rows of the finished tunes under ``root`` (``tune_report.records``): each tune's returned weights on
    each of its worlds; a ``fixed`` tune's weights as "untuned"."""
    from pathplan_cli import config
    from pathplan_cli.analysis.tune_report import records
    from pathplan_cli.core.team import TeamScene, is_team
    from pathplan_cli.learn.runner import runner_for
    from pathplan_cli.learn.team_metrics import team_summary

    rows = []
    for rec in records(root):
        d = rec["dir"]
        exp = config.load_experiment(d / "experiment.yaml")
        lo, hi = json.loads((d / "tune.json").read_text()).get("box", (0.01, 100.0))
        how = _terms(exp) + (", team-goal reward" if exp.reward.team == "goal" else "")
        how += f", box [{lo:g}, {hi:g}]" if (lo, hi) != (0.01, 100.0) else ""
        b = np.asarray(rec["weights"], float)
        used = json.loads((d / "result.json").read_text())["used"]
        for wf in sorted((d / "worlds").glob("*.yaml")):
            world = config.load_world(wf)
            if not is_team(world, exp):
                raise PathplanError(f"{d}: a tune of one robot ({world.name}), not of a team")
            team = TeamScene.build(world, exp)
            runner, _ = runner_for(team, exp)
            rows.append(
                {
                    "world": world.name,
                    "config": f"untuned: {_terms(exp)}"
                    if rec["method"] == "fixed"
                    else f"tuned by {rec['method']}: {how}",
                    "seed": int(rec["seed"]),
                    "episodes": int(used),
                    "metrics": team_summary(team, exp, b, n_eval, EVAL_SEED + int(rec["seed"]), runner),
                    "weights": b.tolist(),
                }
            )
    return rows


def _cell(values: list, pct: bool = False, unit: str = "seeds") -> str:
    v = [x for x in values if x is not None]
    if not v:
        return "-"
    f = (lambda x: f"{100 * x:.1f} %") if pct else (lambda x: f"{x:.2f}")
    s = f(np.mean(v)) + (f" ± {f(np.std(v, ddof=1))}" if len(v) > 1 else "")
    return s + (f" ({len(v)} of {len(values)} {unit})" if len(v) < len(values) else "")


def meets_goal(rows: list[dict]) -> bool:
    """Every seed's success >= 0.95 and robot-robot contacts <= 1 %."""
    return all(
        r["metrics"]["success_rate"] >= GOAL["success_rate"]
        and r["metrics"]["robot_robot_collision_rate"] <= GOAL["robot_robot_collision_rate"]
        for r in rows
    )


def groups(rows: list[dict]) -> dict[tuple[str, str], list[dict]]:
    """Rows by (world, configuration): worlds in the order first seen, configurations untuned, learned,
    tuned, then ORCA (each kind in the order first seen), each sorted by seed; of two rows of
    the same world, configuration and seed (an untuned planner scored by a learned run and a tune
    alike) the first."""
    out: dict[tuple[str, str], list[dict]] = {}
    for r in rows:
        same = out.setdefault((r["world"], r["config"]), [])
        if all(x["seed"] != r["seed"] for x in same):
            same.append(r)
    worlds = list(dict.fromkeys(w for w, _ in out))
    keys = sorted(out, key=lambda k: (worlds.index(k[0]), _rank(k[1])))  # stable within a kind
    return {k: sorted(out[k], key=lambda r: r["seed"]) for k in keys}


def _rank(config: str) -> int:
    """Untuned, learned, tuned, then ORCA; the order seen within each."""
    return next((i for i, p in enumerate(("untuned", "learned", "tuned")) if config.startswith(p)), 3)


def by_family(rows: list[dict], index: Path) -> list[dict]:
    """Rows of a world suite as rows of its families (``index.csv``'s ``family``): each world's mean
    over seeds becomes one "seed" of its family, numbered by the world's ``index``."""
    import csv

    with open(index, encoding="utf-8") as f:
        fam = {Path(r["file"]).stem: (r["family"], int(r["index"])) for r in csv.DictReader(f)}
    missing = sorted({r["world"] for r in rows} - set(fam))
    if missing:
        raise PathplanError(f"--index {index}: no row for the world(s) {', '.join(missing[:5])}")
    out = []
    for (world, config), rs in groups(rows).items():
        family, i = fam[world]
        metrics = {
            k: (float(np.mean(v)) if (v := [r["metrics"][k] for r in rs if r["metrics"][k] is not None]) else None)
            for k, _ in COLUMNS
        }
        out.append({"world": f"{family} ({Path(index).parent.name})", "config": config, "seed": i,
                    "episodes": max(r["episodes"] for r in rs), "metrics": metrics})  # fmt: skip
    return out


def table(rows: list[dict], unit: str = "seeds") -> str:
    """One Markdown table per world: a line per configuration, each metric mean ± sd over seeds, and
    whether every seed meets :data:`GOAL` (``unit="worlds"``, rows of :func:`by_family`: how many worlds do)."""
    g = groups(rows)
    lines = []
    for world in dict.fromkeys(w for w, _ in g):
        lines += [
            f"**{world}**\n",
            f"| configuration | {unit} | learning episodes | " + " | ".join(c for _, c in COLUMNS) + " | goal met |",
            "| --- | --- | --- |" + " --- |" * len(COLUMNS) + " --- |",
        ]
        for (w, config), rs in g.items():
            if w != world:
                continue
            cells = [_cell([r["metrics"][k] for r in rs], k.endswith("rate"), unit) for k, _ in COLUMNS]
            seeds = ", ".join(str(r["seed"]) for r in rs) if len(rs) <= 5 else f"{len(rs)}"
            episodes = f"{max(r['episodes'] for r in rs):,}"
            met = sum(meets_goal([r]) for r in rs)
            goal = ("yes" if met == len(rs) else "no") if unit == "seeds" else f"{met} of {len(rs)}"
            lines.append(f"| {config} | {seeds} | {episodes} | " + " | ".join(cells) + f" | {goal} |")
        lines.append("")
    return "\n".join(lines)


def figure(rows: list[dict], png: Path, title: str = "") -> Path:
    """Success and robot-robot contact rate of each configuration, a panel per world: bars are the
    mean over seeds, dots the seeds; the goal's lines dashed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    g = groups(rows)
    worlds = list(dict.fromkeys(w for w, _ in g))
    configs = list(dict.fromkeys(c for _, c in g))
    fig, axes = plt.subplots(1, len(worlds), figsize=(4.2 * len(worlds), 0.45 * len(configs) + 1.6), squeeze=False)
    y = np.arange(len(configs))
    for ax, world in zip(axes[0], worlds, strict=True):
        for key, color, dy in (("success_rate", "C2", -0.2), ("robot_robot_collision_rate", "C3", 0.2)):
            means = [
                np.mean([r["metrics"][key] for r in g[(world, c)]]) if (world, c) in g else np.nan for c in configs
            ]
            ax.barh(y + dy, means, height=0.4, color=color, alpha=0.6, label=dict(COLUMNS)[key])
            for i, c in enumerate(configs):
                for r in g.get((world, c), []):
                    ax.plot(r["metrics"][key], i + dy, "k.", ms=3)
        ax.axvline(GOAL["success_rate"], color="C2", ls="--", lw=0.8)
        ax.axvline(GOAL["robot_robot_collision_rate"], color="C3", ls="--", lw=0.8)
        ax.set_xlim(0, 1)
        ax.set_title(world)
        ax.set_yticks(y, configs if ax is axes[0][0] else [""] * len(configs), fontsize=8)
        ax.invert_yaxis()
        ax.set_xlabel("rate over evaluation episodes")
    axes[0][0].legend(loc="lower right", fontsize=7)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return png
