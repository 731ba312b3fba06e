"""What a team's reward pays for each outcome: the stochastic episodes of team_results.py's runs by class.

For every run in a results file of ``scripts/team_results.py`` (default the clipped set's,
docs/team-results-clip.json) and for its initial and its learned weights: ``--eval``
stochastic episodes (evaluation seed 1000 + seed, as there), split into four classes:
success (all arrive, no collision), arrive but a robot-robot collision, arrive but an
obstacle collision (and no robot-robot one), not all arrive; each class's share and mean
team R. ``--b3 X`` adds a what-if row per run: the learned weights with b3 set to X.
If the reward paid more for a collision than for a safe pass, learning would climb
towards collisions; this prints whether it does. Prints a markdown table.

    python scripts/team_outcomes.py docs/team-results-clip.json --eval 2000
    python scripts/team_outcomes.py docs/team-results-clip.json --b3 0 2 --worlds team_swap
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from pathplan_cli.config import load_experiment, load_world
from pathplan_cli.core.team import TeamScene
from pathplan_cli.learn.runner import runner_for
from pathplan_cli.learn.team_metrics import team_episodes

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENT = {"repulsion, clip_weights": "team_clip", "repulsion": "team"}
CLASSES = ("success", "arrive, robot-robot hit", "arrive, obstacle hit", "not all arrive")


def classes(rows: dict) -> dict[str, np.ndarray]:
    arrived, rr, ro = rows["arrived"], rows["rr"], rows["ro"]
    return dict(zip(CLASSES, (arrived & ~rr & ~ro, arrived & rr, arrived & ~rr & ro, ~arrived), strict=True))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", nargs="?", default=str(ROOT / "docs" / "team-results-clip.json"))
    ap.add_argument("--eval", type=int, default=2000)
    ap.add_argument("--b3", type=float, nargs="*", default=[], help="what-if: the learned b with b3 set to each")
    ap.add_argument("--worlds", nargs="*", default=None, help="only these worlds")
    a = ap.parse_args()
    print("| world | seed | weights | " + " | ".join(f"{c}: share, mean R" for c in CLASSES) + " |")
    print("| --- | --- | --- |" + " --- |" * len(CLASSES))
    for r in json.loads(Path(a.results).read_text()):
        if r["case"] not in EXPERIMENT:
            continue  # the attraction, the control, team_safe: not this question
        if a.worlds and r["world"] not in a.worlds:
            continue
        exp = load_experiment(ROOT / "experiments" / f"{EXPERIMENT[r['case']]}.yaml")
        team = TeamScene.build(load_world(ROOT / "worlds" / "teams" / f"{r['world']}.yaml"), exp)
        runner, _ = runner_for(team, exp)
        runs = [("initial", r["b_initial"]), ("learned", r["b_learned"])]
        runs += [(f"learned, b3 = {x:g}", [*r["b_learned"][:2], x, *r["b_learned"][3:]]) for x in a.b3]
        for tag, weights in runs:
            rows = team_episodes(team, exp, weights, a.eval, 1000 + r["seed"], runner)
            cells = []
            for mask in classes(rows).values():
                share = mask.mean()
                cells.append(f"{share:.2f}, {rows['R'][mask].mean():.2f}" if mask.any() else "0.00, -")
            b = ", ".join(f"{x:.2f}" for x in weights)
            print(f"| {r['world']} | {r['seed']} | {tag} ({b}) | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
