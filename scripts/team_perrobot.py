"""Per-robot weights against shared weights on a team world: before and after learning, 3 seeds.

For each seed: the team's metrics at the initial weights, ``--episodes`` learning
episodes with per-robot weights (``objective.weight_field: {kind: robot}``, the
compiled team loop), the metrics at the learned rows (``--eval`` stochastic
episodes, evaluation seed 1000 + seed, as ``scripts/team_results.py``) and the
deterministic paths. The shared-weights numbers to compare with are
docs/multi-robot.md's tables (same world, experiment, seeds and evaluation).
Writes docs/team-perrobot.json and docs/team_<world>_perrobot_learned.png (seed 0).

    python scripts/team_perrobot.py --world team_swap --episodes 1000000 --eval 2000
    python scripts/team_perrobot.py --world team_crossing --episodes 1000000 --eval 2000 \
        --out docs/team-perrobot-crossing.json
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from team_results import learn_and_score  # noqa: E402

from pathplan_cli.analysis.team_plots import plot_team_episode  # noqa: E402
from pathplan_cli.config import Experiment, load_experiment, load_world, parse  # noqa: E402
from pathplan_cli.core.team import TeamScene, team_rollout  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def per_robot(exp: Experiment, seed: int, episodes: int) -> Experiment:
    data = exp.model_dump(mode="json")
    data["objective"]["weight_field"] = {"kind": "robot"}
    data["learning"].update(seed=seed, episodes=episodes)
    return parse(Experiment, data, "per-robot")


def draw(world, ep, b: np.ndarray) -> Path:
    """The deterministic team episode ``ep`` at learned per-robot weights ``b`` (R, K) -> docs/team_<world>_perrobot_learned.png."""
    rows = [f"{r.name} ({', '.join(f'{x:.2f}' for x in row)})" for r, row in zip(world.team, b, strict=True)]
    lines = ["; ".join(rows[i : i + 2]) for i in range(0, len(rows), 2)]
    title = "\n".join([f"{world.name}, deterministic, learned per-robot b:", *lines])
    path = ROOT / "docs" / f"team_{world.name.removeprefix('team_')}_perrobot_learned.png"
    plot_team_episode(world, ep, path, title)
    return path


def one(world_name: str, exp_name: str, seed: int, episodes: int, n_eval: int, figure: bool) -> dict:
    world = load_world(ROOT / "worlds" / "teams" / f"{world_name}.yaml")
    exp = per_robot(load_experiment(ROOT / "experiments" / f"{exp_name}.yaml"), seed, episodes)
    rec, (_, b), (_, det1) = learn_and_score(world, exp, n_eval)
    if figure:
        draw(world, det1, b)
    return {"world": world_name, "experiment": exp_name, "seed": seed, "robots": [r.name for r in world.team], **rec}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--world", default="team_swap")
    ap.add_argument("--experiment", default="team")
    ap.add_argument("--episodes", type=int, default=1_000_000)
    ap.add_argument("--eval", type=int, default=2000)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "team-perrobot.json")
    ap.add_argument("--figure-only", action="store_true", help="redraw the first seed's figure from --out")
    a = ap.parse_args()
    if a.figure_only:
        r = json.loads(a.out.read_text())["results"][0]
        world = load_world(ROOT / "worlds" / "teams" / f"{r['world']}.yaml")
        exp = per_robot(load_experiment(ROOT / "experiments" / f"{r['experiment']}.yaml"), r["seed"], r["episodes"])
        b = np.array(r["b_learned"])
        print(draw(world, team_rollout(TeamScene.build(world, exp), b, exp.policy.temperature, exp.reward), b))
        return
    t0 = time.perf_counter()
    results = []
    for s in a.seeds:
        results.append(one(a.world, a.experiment, s, a.episodes, a.eval, figure=s == a.seeds[0]))
        r = results[-1]
        print(f"seed {s}: {r['learn_seconds']:.0f} s, b = {np.round(r['b_learned'], 2).tolist()}, "
              f"rr {r['before']['robot_robot_collision_rate']:.3f} -> {r['after']['robot_robot_collision_rate']:.3f}, "
              f"success {r['before']['success_rate']:.3f} -> {r['after']['success_rate']:.3f}", flush=True)  # fmt: skip
    doc = {"command": f"python scripts/team_perrobot.py --world {a.world} --experiment {a.experiment} "
                      f"--episodes {a.episodes} --eval {a.eval}",
           "seconds": time.perf_counter() - t0, "results": results}  # fmt: skip
    a.out.write_text(json.dumps(doc, indent=1))
    print(f"{a.out} ({doc['seconds']:.0f} s)")


if __name__ == "__main__":
    main()
