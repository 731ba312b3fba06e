"""The weight-field experiment of docs/weight-field.md: global weights vs fields of 2x2, 4x4, 8x8.

    .venv/bin/python scripts/weight_field_experiment.py run OUT [--episodes N] [--workers 2]
    .venv/bin/python scripts/weight_field_experiment.py report OUT
    .venv/bin/python scripts/weight_field_experiment.py figures OUT     # into docs/

``run`` makes one run directory per (world, field, seed) under OUT and learns
them on a process pool (a run already finished is skipped, one cut short is
resumed); ``report`` prints the table (mean R of the last 10,000 episodes,
mean +- sd over seeds) and the locality of the learned deterministic paths as
JSON (OUT/report.json) and draws the figures into OUT/figures.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

WORLDS = ("fig1", "box_and_door")
FIELDS = ((1, 1), (2, 2), (4, 4), (8, 8))  # (1, 1): no field, the paper's global weights
SEEDS = (0, 1, 2)


def run_name(world: str, cells: tuple[int, int], seed: int) -> str:
    field = "global" if cells == (1, 1) else f"{cells[0]}x{cells[1]}"
    return f"{world}-{field}-s{seed}"


def make_runs(out: Path, episodes: int) -> list[Path]:
    from pathplan_cli import config
    from pathplan_cli.runs import training

    dirs = []
    for world in WORLDS:
        for cells in FIELDS:
            for seed in SEEDS:
                d = out / run_name(world, cells, seed)
                dirs.append(d)
                if (d / "checkpoint.json").exists():
                    continue
                w = config.load_world(world)
                e = config.with_overrides(config.load_experiment("paper"), seed=seed, episodes=episodes)
                if cells != (1, 1):
                    e = config.with_overrides(e, weight_field={"cells": list(cells)})
                training.create_run(w, e, d)
    return dirs


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("what", choices=("run", "report", "figures"))
    ap.add_argument("out", type=Path)
    ap.add_argument("--episodes", type=int, default=1_000_000)
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    if a.what == "run":
        from concurrent.futures import ProcessPoolExecutor

        from pathplan_cli.runs.sweep import run_job

        dirs = make_runs(a.out, a.episodes)
        with ProcessPoolExecutor(max_workers=a.workers) as pool:
            for d, s in zip(dirs, pool.map(run_job, dirs)):
                print(f"{d.name}: mean R last 10k {s.mean_R_last:.3f}, {s.wall_seconds:.0f} s", flush=True)
                (d / "summary.json").write_text(
                    json.dumps({"mean_R_last": s.mean_R_last, "wall_seconds": s.wall_seconds, "final": s.final})
                )
    elif a.what == "figures":
        for f in figures(a.out, Path("docs")):
            print(f)
    else:
        doc = report(a.out)
        (a.out / "report.json").write_text(json.dumps(doc, indent=2))
        print(markdown(doc))


# ------------------------------------------------------------------ report
def learned_weights(run_dir: Path):
    """``(initial (3,), learned (3,) or (C, 3))`` from ``weights.json``."""
    import numpy as np

    from pathplan_cli.core.field import flat

    wj = json.loads((run_dir / "weights.json").read_text())
    return np.array(wj["initial"], float), (flat(wj["field"]) if "field" in wj else np.array(wj["final"], float))


def locality(scene, p0, p1) -> dict:
    """Where the learned path ``p1`` leaves the unlearned ``p0`` (both (N+1, 2)): the first step that
    differs, the steps that differ, the largest gap, and the cells (of a 10 x 10 grid) the differing
    steps of ``p1`` are in."""
    import numpy as np

    n = min(len(p0), len(p1))
    gap = np.hypot(*(p0[:n] - p1[:n]).T)
    diff = np.flatnonzero(gap > 0.5)
    first = int(diff[0]) if len(diff) else None
    W, H = scene.geometry.width, scene.geometry.height
    cells = sorted({(int(x * 10 // W), int(y * 10 // H)) for x, y in p1[first:]} if first is not None else set())
    far = np.flatnonzero(gap > 5.0)
    return {
        "gap": [round(float(g), 2) for g in gap],
        "first_step_5_apart": int(far[0]) if len(far) else None,
        "first_differing_step": first,
        "steps_compared": int(n),
        "differing_steps": int(len(diff)) + abs(len(p0) - len(p1)),
        "max_gap": float(gap.max()),
        "same_prefix": p0[: first if first is not None else n].tolist(),
        "differing_10x10_cells": cells,
    }


def visits(scene, exp, b, episodes: int = 2000, seed: int = 7) -> dict:
    """Steps per cell of the stochastic policy at fixed ``b``: how many cells it uses, and the
    median steps per episode in a used cell."""
    import numpy as np

    from pathplan_cli.core.field import start_field
    from pathplan_cli.core.records import EpisodeBatch
    from pathplan_cli.learn.reinforce import LearnerState
    from pathplan_cli.learn.runner import runner_for

    frozen = exp.model_copy(update={"learning": exp.learning.model_copy(update={"epsilon": 0.0})})
    b = np.asarray(b, float)
    b = b if b.ndim == 2 or scene.n_cells == 1 else start_field(b, scene.cells)
    st = LearnerState(b=b.copy(), rng=np.random.default_rng(seed), grad=np.zeros(b.shape))
    runner, _ = runner_for(scene, frozen)
    buf = EpisodeBatch.empty(episodes, scene.max_steps)
    runner(scene, frozen, st, st.rng.random((episodes, scene.max_steps)), buf)
    counts = np.zeros(scene.n_cells)
    for i in range(episodes):
        for p in buf.positions[i, : buf.steps[i]]:
            counts[scene.cell(p)] += 1
    used = counts[counts > 0] / episodes
    return {"cells_used": int((counts > 0).sum()), "median_steps_per_used_cell": float(np.median(used))}


def report(out: Path) -> dict:
    import numpy as np

    from pathplan_cli import config
    from pathplan_cli.core.objective import Scene
    from pathplan_cli.learn.evaluate import describe, deterministic
    from pathplan_cli.runlog import read_log

    rows, runs = [], {}
    for world in WORLDS:
        for cells in FIELDS:
            Rs, early, per = [], [], []
            for seed in SEEDS:
                d = out / run_name(world, cells, seed)
                w, e = config.load_world(d / "world.yaml"), config.load_experiment(d / "experiment.yaml")
                scene = Scene.build(w, e)
                log = read_log(d)
                R = log.R
                Rs.append(float(R[-10_000:].mean()))
                early.append([float(R[k : k + 10_000].mean()) for k in (0, 40_000, 90_000, 490_000)])
                b0, b1 = learned_weights(d)
                p0, p1 = deterministic(scene, e, b0), deterministic(scene, e, b1)
                item = {
                    "episodes": int(len(R)),
                    "mean_R_last_10k": Rs[-1],
                    "deterministic_initial": describe(p0),
                    "deterministic_learned": describe(p1),
                    "locality": locality(scene, p0.positions, p1.positions),
                    "visits": visits(scene, e, b1),
                    "path": p1.positions.tolist(),
                }
                per.append(item)
                runs[d.name] = item
            rows.append(
                {
                    "world": world,
                    "field": "global" if cells == (1, 1) else f"{cells[0]}x{cells[1]}",
                    "mean_R_last_10k": float(np.mean(Rs)),
                    "sd": float(np.std(Rs, ddof=1)),
                    "per_seed": Rs,
                    "mean_R_at_10k_50k_100k_500k": np.mean(early, axis=0).tolist(),
                    "learned_det_R": [p["deterministic_learned"]["R"] for p in per],
                    "first_differing_step": [p["locality"]["first_differing_step"] for p in per],
                    "first_step_5_apart": [p["locality"]["first_step_5_apart"] for p in per],
                    "cells_used": [p["visits"]["cells_used"] for p in per],
                    "median_steps_per_used_cell": [p["visits"]["median_steps_per_used_cell"] for p in per],
                }
            )
    return {"table": rows, "runs": runs}


def markdown(doc: dict) -> str:
    lines = [
        "| world | weights | mean R, last 10,000 (± sd, 3 seeds) | per seed | learned path's R | "
        "first step the learned path differs from the unlearned one (by > 5 units) | cells used | steps per used cell |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in doc["table"]:
        lines.append(
            f"| {r['world']} | {r['field']} | {r['mean_R_last_10k']:.3f} ± {r['sd']:.3f} | "
            + ", ".join(f"{x:.3f}" for x in r["per_seed"])
            + " | "
            + ", ".join(f"{x:.2f}" for x in r["learned_det_R"])
            + " | "
            + ", ".join(f"{a} ({b})" for a, b in zip(r["first_differing_step"], r["first_step_5_apart"]))
            + f" | {', '.join(str(x) for x in r['cells_used'])} | "
            + ", ".join(f"{x:.1f}" for x in r["median_steps_per_used_cell"])
            + " |"
        )
    lines += ["", "| world | weights | mean R over episodes 0-10k, 40-50k, 90-100k, 490-500k |", "|---|---|---|"]
    for r in doc["table"]:
        lines.append(
            f"| {r['world']} | {r['field']} | " + ", ".join(f"{x:.3f}" for x in r["mean_R_at_10k_50k_100k_500k"]) + " |"
        )
    return "\n".join(lines)


# ------------------------------------------------------------------ figures for docs/weight-field.md
def figures(out: Path, docs: Path) -> list[Path]:
    import shutil

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from pathplan_cli import config
    from pathplan_cli.analysis.drawing import draw_world
    from pathplan_cli.analysis.stats import window_means
    from pathplan_cli.core.objective import Scene
    from pathplan_cli.learn.evaluate import deterministic
    from pathplan_cli.runlog import read_log

    made = []
    # the learned deterministic paths, every world x field, 3 seeds each, on the unlearned one
    fig, axes = plt.subplots(len(WORLDS), len(FIELDS), figsize=(4.2 * len(FIELDS), 4.4 * len(WORLDS)))
    for i, world in enumerate(WORLDS):
        for j, cells in enumerate(FIELDS):
            ax = axes[i, j]
            for seed, color in zip(SEEDS, ("tab:blue", "tab:orange", "tab:green")):
                d = out / run_name(world, cells, seed)
                w, e = config.load_world(d / "world.yaml"), config.load_experiment(d / "experiment.yaml")
                scene = Scene.build(w, e)
                b0, b1 = learned_weights(d)
                if seed == SEEDS[0]:
                    draw_world(ax, w)
                    p0 = deterministic(scene, e, b0).positions
                    ax.plot(*p0.T, "--o", color="black", ms=2, lw=1.0, label="unlearned")
                    W, H = scene.geometry.width, scene.geometry.height
                    for x in np.arange(1, cells[0]) * W / cells[0]:
                        ax.axvline(x, color="0.6", lw=0.5)
                    for y in np.arange(1, cells[1]) * H / cells[1]:
                        ax.axhline(y, color="0.6", lw=0.5)
                p1 = deterministic(scene, e, b1)
                mark = " (collides)" if p1.collision_steps else ("" if p1.arrived else " (no arrival)")
                ax.plot(*p1.positions.T, "-", color=color, lw=1.3, label=f"seed {seed}, R {p1.R:.2f}{mark}")
            ax.set_xlim(0, W)
            ax.set_ylim(0, H)
            ax.set_aspect("equal")
            name = "global weights" if cells == (1, 1) else f"field {cells[0]} x {cells[1]}"
            ax.set_title(f"{world}: {name}", fontsize=10)
            ax.legend(loc="lower right", fontsize=6.5)
    fig.suptitle("Deterministic paths after 10^6 episodes (dashed: the unlearned b = (1, 1, 1))", fontsize=11)
    fig.tight_layout()
    made.append(docs / "weight-field-paths.png")
    fig.savefig(made[-1], dpi=90)
    plt.close(fig)
    # learning curves: mean R per 10,000 episodes, mean over seeds
    fig, axes = plt.subplots(1, len(WORLDS), figsize=(7.0 * len(WORLDS), 4.2))
    for ax, world in zip(axes, WORLDS):
        for cells in FIELDS:
            curves = []
            for seed in SEEDS:
                x, m = window_means(read_log(out / run_name(world, cells, seed)).R, 10_000)
                curves.append(m)
            n = min(len(c) for c in curves)
            c = np.array([c[:n] for c in curves])
            name = "global" if cells == (1, 1) else f"{cells[0]} x {cells[1]}"
            line = ax.plot(x[:n], c.mean(axis=0), lw=1.3, label=name)[0]
            ax.fill_between(x[:n], c.min(axis=0), c.max(axis=0), color=line.get_color(), alpha=0.15)
        ax.set_xscale("log")
        ax.set_title(f"{world}: mean R per 10,000 episodes (3 seeds, band = min..max)", fontsize=10)
        ax.set_xlabel("episode")
        ax.set_ylabel("R")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    made.append(docs / "weight-field-learning.png")
    fig.savefig(made[-1], dpi=90)
    plt.close(fig)
    # the learned field itself, from pathplan plot, for the designed world's 4 x 4 and 8 x 8, seed 0
    for cells in ((4, 4), (8, 8)):
        d = out / run_name("box_and_door", cells, SEEDS[0])
        if not (d / "fig7_weight_field.png").exists():
            from pathplan_cli.analysis.plots import plot_run

            plot_run(d)
        made.append(docs / f"weight-field-box_and_door-{cells[0]}x{cells[1]}.png")
        shutil.copy(d / "fig7_weight_field.png", made[-1])
    return made


if __name__ == "__main__":
    main()
