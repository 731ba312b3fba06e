"""The weight-field study of docs/weight-field.md, read from a finished sweep of
``experiments/sweeps/weight-field.yaml``: per world and field, the last window's mean R over seeds,
the learned deterministic path against the unlearned one, the cells the learned policy visits and
mean R in four early windows; and the study's figures. Nothing is printed.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from pathplan_cli.analysis.sweep_report import finished_rows
from pathplan_cli.errors import PathplanError

WINDOW = 10_000
EARLY = (0, 40_000, 90_000, 490_000)
"""Starts of the early windows of :data:`WINDOW` episodes."""
COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple")


def field_name(exp) -> str:
    f = exp.objective.weight_field
    return "global" if f is None else f"{f.cells[0]}x{f.cells[1]}"


def _inputs(run_dir: Path):
    from pathplan_cli import config

    return config.load_world(run_dir / "world.yaml"), config.load_experiment(run_dir / "experiment.yaml")


def groups(out: Path) -> dict[tuple[str, str], list[Path]]:
    """The runs of the sweep in ``out`` (its ``summary.csv``), by (world, field) in the sweep's order,
    by seed within a group; every run must be done."""
    rows = finished_rows(out)
    found: dict[tuple[str, str], list[tuple[int, Path]]] = {}
    for r in rows:
        d = Path(r["run_dir"]) if Path(r["run_dir"]).is_dir() else out / r["name"]
        w, e = _inputs(d)
        if w.robots is not None or e.objective.interaction is not None:
            raise PathplanError(f"{d}: a team's run; the weight-field study is of one robot (`pathplan report team`)")
        found.setdefault((r["world"], field_name(e)), []).append((e.learning.seed, d))
    order = {"global": 0}
    key = lambda k: (list(dict.fromkeys(w for w, _ in found)).index(k[0]), order.get(k[1], 1), _cells(k[1]))  # noqa: E731
    return {k: [d for _, d in sorted(found[k])] for k in sorted(found, key=key)}


def _cells(name: str) -> int:
    return 1 if name == "global" else int(np.prod([int(x) for x in name.split("x")]))


def learned_weights(run_dir: Path):
    """``(initial (3,), learned (3,) or (C, 3))`` from ``weights.json``."""
    from pathplan_cli.core.field import flat

    wj = json.loads((run_dir / "weights.json").read_text())
    return np.array(wj["initial"], float), (flat(wj["field"]) if "field" in wj else np.array(wj["final"], float))


def locality(scene, p0, p1) -> dict:
    """Where the learned path ``p1`` leaves the unlearned ``p0`` (both (N+1, 2)): the first step that
    differs, the steps that differ, the largest gap, and the cells (of a 10 x 10 grid) the differing
    steps of ``p1`` are in."""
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


def _window(R: np.ndarray, start: int) -> float | None:
    return float(R[start : start + WINDOW].mean()) if start < len(R) else None


def report(out: Path) -> dict:
    """``{"table": one row per (world, field), "runs": per run}``, JSON-ready."""
    from pathplan_cli.core.objective import Scene
    from pathplan_cli.learn.evaluate import describe, deterministic
    from pathplan_cli.runlog import read_log

    rows, per_run = [], {}
    for (world, field), dirs in groups(out).items():
        Rs, early, per = [], [], []
        for d in dirs:
            w, e = _inputs(d)
            scene = Scene.build(w, e)
            R = read_log(d).R
            Rs.append(float(R[-WINDOW:].mean()))
            early.append([_window(R, k) for k in EARLY])
            b0, b1 = learned_weights(d)
            p0, p1 = deterministic(scene, e, b0), deterministic(scene, e, b1)
            item = {
                "seed": e.learning.seed,
                "episodes": int(len(R)),
                "mean_R_last_10k": Rs[-1],
                "deterministic_initial": describe(p0),
                "deterministic_learned": describe(p1),
                "locality": locality(scene, p0.positions, p1.positions),
                "visits": visits(scene, e, b1),
                "path": p1.positions.tolist(),
            }
            per.append(item)
            per_run[str(d.relative_to(out))] = item
        rows.append(
            {
                "world": world,
                "field": field,
                "seeds": [p["seed"] for p in per],
                "mean_R_last_10k": float(np.mean(Rs)),
                "sd": float(np.std(Rs, ddof=1)) if len(Rs) > 1 else 0.0,
                "per_seed": Rs,
                "mean_R_at_10k_50k_100k_500k": [
                    None if any(x is None for x in col) else float(np.mean(col)) for col in zip(*early)
                ],
                "learned_det_R": [p["deterministic_learned"]["R"] for p in per],
                "first_differing_step": [p["locality"]["first_differing_step"] for p in per],
                "first_step_5_apart": [p["locality"]["first_step_5_apart"] for p in per],
                "cells_used": [p["visits"]["cells_used"] for p in per],
                "median_steps_per_used_cell": [p["visits"]["median_steps_per_used_cell"] for p in per],
            }
        )
    return {"table": rows, "runs": per_run}


def markdown(doc: dict) -> str:
    seeds = max(len(r["per_seed"]) for r in doc["table"])
    lines = [
        f"| world | weights | mean R, last 10,000 (± sd, {seeds} seeds) | per seed | learned path's R | "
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
        cells = ", ".join("-" if x is None else f"{x:.3f}" for x in r["mean_R_at_10k_50k_100k_500k"])
        lines.append(f"| {r['world']} | {r['field']} | {cells} |")
    return "\n".join(lines) + "\n"


def figures(out: Path, docs: Path) -> list[Path]:
    """``weight-field-paths.png``, ``weight-field-learning.png`` and the learned fields of box_and_door
    (4x4 and 8x8, the first seed, when the sweep has them) into ``docs``."""
    import shutil

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pathplan_cli.analysis.drawing import draw_world
    from pathplan_cli.analysis.stats import window_means
    from pathplan_cli.core.objective import Scene
    from pathplan_cli.learn.evaluate import deterministic
    from pathplan_cli.runlog import read_log

    gs = groups(out)
    worlds = list(dict.fromkeys(w for w, _ in gs))
    fields = list(dict.fromkeys(f for _, f in gs))
    docs.mkdir(parents=True, exist_ok=True)
    made = []
    fig, axes = plt.subplots(len(worlds), len(fields), figsize=(4.2 * len(fields), 4.4 * len(worlds)), squeeze=False)
    episodes = 0
    for i, world in enumerate(worlds):
        for j, field in enumerate(fields):
            ax = axes[i, j]
            for k, d in enumerate(gs.get((world, field), [])):
                w, e = _inputs(d)
                scene = Scene.build(w, e)
                b0, b1 = learned_weights(d)
                W, H = scene.geometry.width, scene.geometry.height
                if k == 0:
                    draw_world(ax, w)
                    p0 = deterministic(scene, e, b0).positions
                    ax.plot(*p0.T, "--o", color="black", ms=2, lw=1.0, label="unlearned")
                    nx, ny = scene.cells
                    for x in np.arange(1, nx) * W / nx:
                        ax.axvline(x, color="0.6", lw=0.5)
                    for y in np.arange(1, ny) * H / ny:
                        ax.axhline(y, color="0.6", lw=0.5)
                p1 = deterministic(scene, e, b1)
                episodes = max(episodes, e.learning.episodes)
                mark = " (collides)" if p1.collision_steps else ("" if p1.arrived else " (no arrival)")
                label = f"seed {e.learning.seed}, R {p1.R:.2f}{mark}"
                ax.plot(*p1.positions.T, "-", color=COLORS[k % len(COLORS)], lw=1.3, label=label)
                ax.set_xlim(0, W)
                ax.set_ylim(0, H)
            ax.set_aspect("equal")
            name = "global weights" if field == "global" else f"field {field.replace('x', ' x ')}"
            ax.set_title(f"{world}: {name}", fontsize=10)
            ax.legend(loc="lower right", fontsize=6.5)
    fig.suptitle(f"Deterministic paths after {episodes:,} episodes (dashed: the unlearned b = (1, 1, 1))", fontsize=11)
    fig.tight_layout()
    made.append(docs / "weight-field-paths.png")
    fig.savefig(made[-1], dpi=90)
    plt.close(fig)
    fig, axes = plt.subplots(1, len(worlds), figsize=(7.0 * len(worlds), 4.2), squeeze=False)
    for ax, world in zip(axes[0], worlds):
        seeds = 0
        for field in fields:
            curves = [window_means(read_log(d).R, WINDOW) for d in gs.get((world, field), [])]
            if not curves:
                continue
            seeds = max(seeds, len(curves))
            n = min(len(m) for _, m in curves)
            x, c = curves[0][0][:n], np.array([m[:n] for _, m in curves])
            line = ax.plot(x, c.mean(axis=0), lw=1.3, label=field.replace("x", " x "))[0]
            ax.fill_between(x, c.min(axis=0), c.max(axis=0), color=line.get_color(), alpha=0.15)
        ax.set_xscale("log")
        ax.set_title(f"{world}: mean R per 10,000 episodes ({seeds} seeds, band = min..max)", fontsize=10)
        ax.set_xlabel("episode")
        ax.set_ylabel("R")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    made.append(docs / "weight-field-learning.png")
    fig.savefig(made[-1], dpi=90)
    plt.close(fig)
    for field in ("4x4", "8x8"):
        dirs = gs.get(("box_and_door", field))
        if not dirs:
            continue
        if not (dirs[0] / "fig7_weight_field.png").exists():
            from pathplan_cli.analysis.plots import plot_run

            plot_run(dirs[0])
        made.append(docs / f"weight-field-box_and_door-{field}.png")
        shutil.copy(dirs[0] / "fig7_weight_field.png", made[-1])
    return made
