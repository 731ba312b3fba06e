"""Several robots, before and after learning: the bundled team worlds x 3 seeds -> docs/multi-robot.md.

For every case (world, experiment) and seed: the stochastic team's metrics at the
experiment's initial weights, ``--episodes`` learning episodes with that seed
(the compiled team loop), the metrics at the learned weights (``--eval``
episodes each, evaluation seed 1000 + seed), and the deterministic paths before
and after. Two control cases learn on the same worlds without the repulsion
term. Writes the tables between the markers of docs/multi-robot.md, the
figures docs/team_<world>_{initial,learned}.png (seed 0) and docs/team-results.json.

    python scripts/team_results.py --episodes 1000000 --eval 2000
"""

from __future__ import annotations

import argparse
import json
import re
import time
from pathlib import Path

import numpy as np

from pathplan.analysis.team_plots import plot_team_episode
from pathplan.config import Experiment, load_experiment, load_world, parse
from pathplan.core.team import TeamScene, team_rollout
from pathplan.learn.reinforce import LearnerState, run
from pathplan.learn.runner import runner_for
from pathplan.learn.team_metrics import describe_team, team_episodes, team_stats

ROOT = Path(__file__).resolve().parents[1]
CASES = [  # world, experiment, the interaction terms, episodes as a multiple of --episodes
    ("team_swap", "team", "repulsion", 1.0),
    ("team_crossing", "team", "repulsion", 1.0),
    ("team_together", "team_together", "attraction", 1.0),
    ("team_swap", "team", "none (control)", 1.0),
    ("team_swap", "team_safe", "repulsion, c1 = 0.25, c2 = 0.75", 0.2),
    ("team_crossing", "team_safe", "repulsion, c1 = 0.25, c2 = 0.75", 0.2),
]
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


def experiment_for(name: str, terms: str) -> Experiment:
    exp = load_experiment(ROOT / "experiments" / f"{name}.yaml")
    if terms.startswith("none"):
        data = exp.model_dump(mode="json")
        data["objective"].pop("interaction")
        exp = parse(Experiment, data, f"{name} without interaction")
    return exp


def one(world_name: str, exp: Experiment, seed: int, episodes: int, n_eval: int, figures: bool) -> dict:
    world = load_world(ROOT / "worlds" / "teams" / f"{world_name}.yaml")
    exp = exp.model_copy(update={"learning": exp.learning.model_copy(update={"seed": seed, "episodes": episodes})})
    team = TeamScene.build(world, exp)
    runner, note = runner_for(team, exp)
    assert note is None, note
    state = LearnerState.start(exp)
    b0 = state.b.copy()
    before = team_stats(team_episodes(team, exp, b0, n_eval, 1000 + seed, runner))
    t0 = time.perf_counter()
    state = run(team, exp, state, episodes, runner=runner, chunk=1000)
    wall = time.perf_counter() - t0
    after = team_stats(team_episodes(team, exp, state.b, n_eval, 1000 + seed, runner))
    det0 = team_rollout(team, b0, exp.policy.temperature, exp.reward)
    det1 = team_rollout(team, state.b, exp.policy.temperature, exp.reward)
    if figures:
        for tag, ep, b in (("initial", det0, b0), ("learned", det1, state.b)):
            title = f"{world.name}, deterministic, {tag} b = ({', '.join(f'{x:.2f}' for x in b)})"
            plot_team_episode(world, ep, ROOT / "docs" / f"team_{world_name.removeprefix('team_')}_{tag}.png", title)
    return {
        "world": world_name,
        "seed": seed,
        "terms": list(team.term_names),
        "b_initial": b0.tolist(),
        "b_learned": state.b.tolist(),
        "before": before,
        "after": after,
        "deterministic_before": describe_team(det0),
        "deterministic_after": describe_team(det1),
        "learn_seconds": wall,
        "episodes": episodes,
    }


def cell(values: list) -> str:
    v = [x for x in values if x is not None]
    if not v:
        return "-"
    if len(v) < len(values):
        return f"{np.mean(v):.2f} ({len(v)} of {len(values)} seeds)"
    return f"{np.mean(v):.2f} ± {np.std(v, ddof=1):.2f}" if len(v) > 1 else f"{v[0]:.2f}"


def tables(results: list[dict]) -> str:
    lines = []
    for world, exp_name, terms, _ in CASES:
        rows = [r for r in results if r["world"] == world and r["case"] == terms]
        if not rows:
            continue
        lines.append(f"**{world}**, experiments/{exp_name}.yaml, interaction: {terms}; terms "
                     f"{', '.join(rows[0]['terms'])}; {rows[0]['episodes']:,} learning episodes, {len(rows)} seeds\n")  # fmt: skip
        lines.append("| metric | before learning | after learning |")
        lines.append("| --- | --- | --- |")
        for key, label in METRICS:
            lines.append(
                f"| {label} | {cell([r['before'][key] for r in rows])} | {cell([r['after'][key] for r in rows])} |"
            )
        b = np.array([r["b_learned"] for r in rows])
        lines.append(f"| learned b | {', '.join(f'{x:.2f}' for x in rows[0]['b_initial'])} | "
                     + ", ".join(f"{m:.2f} ± {s:.2f}" for m, s in zip(b.mean(0), b.std(0, ddof=1))) + " |")  # fmt: skip
        det = [(r["deterministic_before"], r["deterministic_after"]) for r in rows[:1]]
        for name, (d0, d1) in zip(("deterministic path",), det):

            def show(d):
                arr = "all arrive" if d["arrived"] else f"{sum(d['robot_arrived'])} of {len(d['robot_arrived'])} arrive"
                return (f"{arr}, makespan {d['makespan']}, robot-robot collisions {d['robot_robot_collisions']}, "
                        f"min distance {d['min_inter_robot_distance']:.2f}")  # fmt: skip

            lines.append(f"| {name} (seed 0) | {show(d0)} | {show(d1)} |")
        lines.append("")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=1_000_000)
    ap.add_argument("--eval", type=int, default=2000)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--no-write", action="store_true", help="print the tables only")
    a = ap.parse_args()
    results = []
    t0 = time.perf_counter()
    for world, exp_name, terms, share in CASES:
        exp = experiment_for(exp_name, terms)
        for seed in a.seeds:
            r = one(
                world,
                exp,
                seed,
                int(a.episodes * share),
                a.eval,
                figures=seed == a.seeds[0] and share == 1.0 and not terms.startswith("none") and not a.no_write,
            )
            r["case"] = terms
            results.append(r)
            print(f"{world} [{terms}] seed {seed}: rr {r['before']['robot_robot_collision_rate']:.3f} -> "
                  f"{r['after']['robot_robot_collision_rate']:.3f}, success {r['before']['success_rate']:.3f} -> "
                  f"{r['after']['success_rate']:.3f}, {r['learn_seconds']:.1f} s", flush=True)  # fmt: skip
    text = tables(results)
    header = (f"Up to {a.episodes:,} learning episodes per run (each table says), seeds {', '.join(map(str, a.seeds))}; each metric over "
              f"{a.eval:,} stochastic episodes (T = 5) per seed, mean ± sd over seeds; "
              f"`python scripts/team_results.py --episodes {a.episodes} --eval {a.eval}` "
              f"({time.perf_counter() - t0:.0f} s in all).\n\n")  # fmt: skip
    print(header + text)
    if a.no_write:
        return
    (ROOT / "docs" / "team-results.json").write_text(json.dumps(results, indent=1))
    doc = ROOT / "docs" / "multi-robot.md"
    body = doc.read_text()
    new = re.sub(
        r"(<!-- team:begin -->\n).*?(<!-- team:end -->)", lambda m: m[1] + header + text + m[2], body, flags=re.S
    )
    doc.write_text(new)


if __name__ == "__main__":
    main()
