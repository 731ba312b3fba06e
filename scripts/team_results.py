"""Several robots, before and after learning: the bundled team worlds x 3 seeds -> docs/multi-robot.md.

For every case (world, experiment) and seed: the stochastic team's metrics at the
experiment's initial weights, ``--episodes`` learning episodes with that seed
(the compiled team loop), the metrics at the learned weights (``--eval``
episodes each, evaluation seed 1000 + seed), and the deterministic paths before
and after. Two control cases learn on the same worlds without the repulsion
term. Writes the tables between the markers of docs/multi-robot.md, the
figures docs/team_<world>_{initial,learned}.png (seed 0) and docs/team-results.json.

``--set clip`` runs the second configuration instead: the swap and crossing
worlds under experiments/team_clip.yaml (team.yaml with ``learning.clip_weights:
true``), written between the ``team-clip`` markers, to docs/team-results-clip.json
and docs/team_<world>_clip_learned.png. Every run also records its learning
curve (``trace``: per window of ``--window`` episodes, the learning episodes'
mean R, collision and arrival rates and b at the window's end). ``--jobs 2``
runs two (case, seed) runs at once, each in its own process.

    python scripts/team_results.py --episodes 1000000 --eval 2000
    python scripts/team_results.py --set clip --episodes 1000000 --eval 2000 --jobs 2
"""

from __future__ import annotations

import argparse
import json
import re
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from pathplan_cli.analysis.team_plots import plot_team_episode
from pathplan_cli.config import Experiment, load_experiment, load_world, parse
from pathplan_cli.core.team import TeamScene, team_rollout
from pathplan_cli.learn.reinforce import LearnerState, run
from pathplan_cli.learn.runner import runner_for
from pathplan_cli.learn.team_metrics import describe_team, team_episodes, team_stats

ROOT = Path(__file__).resolve().parents[1]
SETS = {  # name -> cases: world, experiment, the interaction terms, episodes as a multiple of --episodes
    "paper": [
        ("team_swap", "team", "repulsion", 1.0),
        ("team_crossing", "team", "repulsion", 1.0),
        ("team_together", "team_together", "attraction", 1.0),
        ("team_swap", "team", "none (control)", 1.0),
        ("team_swap", "team_safe", "repulsion, c1 = 0.25, c2 = 0.75", 0.2),
        ("team_crossing", "team_safe", "repulsion, c1 = 0.25, c2 = 0.75", 0.2),
    ],
    "clip": [
        ("team_swap", "team_clip", "repulsion, clip_weights", 1.0),
        ("team_crossing", "team_clip", "repulsion, clip_weights", 1.0),
    ],
}
OUTPUTS = {  # name -> the doc's marker, the results file, the figures' suffix (None: initial and learned)
    "paper": ("team", "team-results.json", None),
    "clip": ("team-clip", "team-results-clip.json", "clip"),
}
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


class Trace:
    """The learning curve: per window of ``window`` learning episodes, their mean R,
    robot-robot and robot-obstacle collision rates, all-arrived rate, and b at the end."""

    def __init__(self, window: int):
        self.window, self.rows, self._acc = window, [], []

    def __call__(self, batch, state) -> None:
        n = batch.n
        self._acc.append(
            (
                batch.R[:n].copy(),
                batch.pair_collided[:n].any(axis=(1, 2)),
                batch.robot_collided[:n].any(axis=(1, 2)),
                batch.arrived[:n].copy(),
            )
        )
        if state.episode % self.window == 0 or sum(len(a[0]) for a in self._acc) >= self.window:
            R, rr, ro, arr = (np.concatenate(x) for x in zip(*self._acc))
            self._acc = []
            self.rows.append(
                {
                    "episode": int(state.episode),
                    "R": float(R.mean()),
                    "robot_robot": float(rr.mean()),
                    "robot_obstacle": float(ro.mean()),
                    "all_arrived": float(arr.mean()),
                    "b": state.b.tolist(),
                }
            )


def learn_and_score(world, exp: Experiment, n_eval: int, on_chunk=None):
    """Learn ``exp`` (its seed and episodes) on the team ``world`` with the compiled team loop.

    Returns the record's common fields (terms, weights before and after, the team's metrics
    over ``n_eval`` stochastic episodes with evaluation seed 1000 + seed before and after
    learning, the deterministic paths described, the learning time), ``(b0, b)`` and the
    deterministic episodes ``(det0, det1)`` at them."""
    seed, episodes = exp.learning.seed, exp.learning.episodes
    team = TeamScene.build(world, exp)
    runner, note = runner_for(team, exp)
    assert note is None, note
    state = LearnerState.start(exp, team.size)
    b0 = state.b.copy()
    before = team_stats(team_episodes(team, exp, b0, n_eval, 1000 + seed, runner))
    t0 = time.perf_counter()
    state = run(team, exp, state, episodes, runner=runner, chunk=1000, on_chunk=on_chunk)
    wall = time.perf_counter() - t0
    after = team_stats(team_episodes(team, exp, state.b, n_eval, 1000 + seed, runner))
    det0 = team_rollout(team, b0, exp.policy.temperature, exp.reward)
    det1 = team_rollout(team, state.b, exp.policy.temperature, exp.reward)
    rec = {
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
    return rec, (b0, state.b), (det0, det1)


def one(
    world_name: str, exp_name: str, terms: str, seed: int, episodes: int, n_eval: int, figures: str | None, window: int
) -> dict:
    """One (case, seed) run; ``figures``: None, or the suffix of the figures' names ('' for the paper's set)."""
    exp = experiment_for(exp_name, terms)
    world = load_world(ROOT / "worlds" / "teams" / f"{world_name}.yaml")
    exp = exp.model_copy(update={"learning": exp.learning.model_copy(update={"seed": seed, "episodes": episodes})})
    trace = Trace(window)
    rec, (b0, b), (det0, det1) = learn_and_score(world, exp, n_eval, on_chunk=trace)
    if figures is not None:
        short = world_name.removeprefix("team_") + (f"_{figures}" if figures else "")
        for tag, ep, bt in (("initial", det0, b0), ("learned", det1, b)):
            if figures and tag == "initial":
                continue  # the same as the paper's set's
            title = f"{world.name}, {exp_name}, deterministic, {tag} b = ({', '.join(f'{x:.2f}' for x in bt)})"
            plot_team_episode(world, ep, ROOT / "docs" / f"team_{short}_{tag}.png", title)
    return {"case": terms, "world": world_name, "seed": seed, **rec, "trace": trace.rows}


def cell(values: list) -> str:
    v = [x for x in values if x is not None]
    if not v:
        return "-"
    if len(v) < len(values):
        return f"{np.mean(v):.2f} ({len(v)} of {len(values)} seeds)"
    return f"{np.mean(v):.2f} ± {np.std(v, ddof=1):.2f}" if len(v) > 1 else f"{v[0]:.2f}"


def tables(results: list[dict], cases: list) -> str:
    lines = []
    for world, exp_name, terms, _ in cases:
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
    ap.add_argument("--set", choices=sorted(SETS), default="paper", help="which configuration to run")
    ap.add_argument("--episodes", type=int, default=1_000_000)
    ap.add_argument("--eval", type=int, default=2000)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--window", type=int, default=100_000, help="learning-curve window [episodes]")
    ap.add_argument("--jobs", type=int, default=1, help="runs at once, one process each")
    ap.add_argument("--no-write", action="store_true", help="print the tables only")
    a = ap.parse_args()
    cases = SETS[a.set]
    marker, results_file, suffix = OUTPUTS[a.set]
    jobs = []
    for world, exp_name, terms, share in cases:
        for seed in a.seeds:
            draw = seed == a.seeds[0] and share == 1.0 and not terms.startswith("none") and not a.no_write
            jobs.append(
                (
                    world,
                    exp_name,
                    terms,
                    seed,
                    int(a.episodes * share),
                    a.eval,
                    (suffix or "") if draw else None,
                    a.window,
                )
            )
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=a.jobs) as pool:
        futures = [pool.submit(one, *job) for job in jobs]
        results = []
        for f in futures:  # in the cases' order, printed as each finishes in turn
            r = f.result()
            results.append(r)
            print(f"{r['world']} [{r['case']}] seed {r['seed']}: rr {r['before']['robot_robot_collision_rate']:.3f} -> "
                  f"{r['after']['robot_robot_collision_rate']:.3f}, success {r['before']['success_rate']:.3f} -> "
                  f"{r['after']['success_rate']:.3f}, {r['learn_seconds']:.1f} s", flush=True)  # fmt: skip
    text = tables(results, cases)
    flags = (f"--set {a.set} " if a.set != "paper" else "") + f"--episodes {a.episodes} --eval {a.eval}"
    flags += f" --jobs {a.jobs}" if a.jobs > 1 else ""
    header = (f"Up to {a.episodes:,} learning episodes per run (each table says), seeds {', '.join(map(str, a.seeds))}; each metric over "
              f"{a.eval:,} stochastic episodes (T = 5) per seed, mean ± sd over seeds; "
              f"`python scripts/team_results.py {flags}` "
              f"({time.perf_counter() - t0:.0f} s in all, {a.jobs} at once).\n\n")  # fmt: skip
    print(header + text)
    if a.no_write:
        return
    (ROOT / "docs" / results_file).write_text(json.dumps(results, indent=1))
    doc = ROOT / "docs" / "multi-robot.md"
    body = doc.read_text()
    pattern = rf"(<!-- {marker}:begin -->\n).*?(<!-- {marker}:end -->)"
    if not re.search(pattern, body, flags=re.S):
        raise SystemExit(f"docs/multi-robot.md has no <!-- {marker}:begin --> ... <!-- {marker}:end --> markers")
    doc.write_text(re.sub(pattern, lambda m: m[1] + header + text + m[2], body, flags=re.S))


if __name__ == "__main__":
    main()
