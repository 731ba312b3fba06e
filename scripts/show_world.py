"""Plot a world, its deterministic paths (initial and given weights) and a few stochastic paths.

.venv/bin/python scripts/show_world.py worlds/fig1.yaml out.png [--weights b1,b2,b3] [--n 30]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from pathplan_cli.config import load_experiment, load_world, obstacle_outlines  # noqa: E402
from pathplan_cli.core.objective import Scene  # noqa: E402
from pathplan_cli.core.team import rollout  # noqa: E402
from pathplan_cli.learn.evaluate import deterministic  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("world")
    ap.add_argument("out")
    ap.add_argument("--experiment", default="experiments/paper.yaml")
    ap.add_argument("--weights", default=None, help="learned weights b1,b2,b3 to draw as well")
    ap.add_argument("--n", type=int, default=20, help="stochastic paths at b=(1,1,1)")
    a = ap.parse_args()
    world, exp = load_world(a.world), load_experiment(a.experiment)
    scene = Scene.build(world, exp)
    fig, ax = plt.subplots(figsize=(7, 7 * world.arena.height / world.arena.width))
    ax.add_patch(plt.Rectangle((0, 0), world.arena.width, world.arena.height, fill=False, lw=2))
    outlines, circles = obstacle_outlines(world)
    for outline in outlines:
        ax.add_patch(plt.Polygon(outline, color="0.5"))
    for cx, cy, r in circles:
        ax.add_patch(plt.Circle((cx, cy), r, color="0.5"))
    rng = np.random.default_rng(0)
    for _ in range(a.n):
        ep = rollout(scene, np.ones(3), exp.policy.temperature, exp.reward, rng.random(scene.max_steps))
        ax.plot(*ep.positions.T, color="tab:blue", alpha=0.25, lw=0.8)
    d = deterministic(scene, exp, np.asarray(exp.objective.weights, float))
    ax.plot(
        *d.positions.T, "o-", color="tab:red", ms=3, label=f"det b0: N={d.arrival_time} coll={list(d.collision_steps)}"
    )
    if a.weights:
        b = [float(x) for x in a.weights.split(",")]
        d2 = deterministic(scene, exp, np.asarray(b, float))
        ax.plot(
            *d2.positions.T,
            "s-",
            color="tab:green",
            ms=3,
            label=f"det {a.weights}: N={d2.arrival_time} coll={list(d2.collision_steps)} clr={d2.min_clearance:.1f}",
        )
    ax.add_patch(plt.Circle(world.goal, world.goal_radius, fill=False, color="k"))
    ax.set_xlim(0, world.arena.width)
    ax.set_ylim(0, world.arena.height)
    ax.set_aspect("equal")
    ax.legend(fontsize=7, loc="lower right")
    fig.savefig(a.out, dpi=90)


if __name__ == "__main__":
    main()
