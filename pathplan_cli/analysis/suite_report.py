"""Does learning raise mean R across a world suite? A sweep's ``summary.csv`` joined with the suite's ``index.csv``.

Per world, the gain is the mean over seeds of ``R_last - R_before`` (the last
window of learning against the stochastic policy at the initial weights, as in
:mod:`pathplan_cli.analysis.sweep_report`). A world "improves" when that mean
exceeds twice its standard error over seeds. Beside it, the mean arrival time of the last window
(learned) and of the policy at the initial weights (untuned, each run's ``before.json``) against the
lower bound, the fewest steps on the candidate lattice (computed from each world's file, next to
``index.csv``). No I/O but the two CSV files, the runs' ``before.json`` and the world files read.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from pathplan_cli.errors import PathplanError

METRICS = ("difficulty_rank", "density", "tortuosity", "path_mean_clearance", "free_clearance_mean")
"""Difficulty metrics of ``index.csv`` that the gain is set against."""
MATERIAL = 0.5
"""A gain in mean R at least this large counts as material (5 % of R's range [0, 10])."""


def per_world(summary_csv: Path, index_csv: Path) -> list[dict]:
    """One row per world: its metrics, seeds, mean and standard error of R_before, R_last and gain."""
    runs: dict[str, list[dict]] = {}
    with open(summary_csv, newline="") as f:
        for r in csv.DictReader(f):
            if r["status"] == "done" and r["gain"]:
                r["arrival_time_before"] = _untuned(summary_csv.parent, r)
                runs.setdefault(r["world"], []).append(r)
    with open(index_csv, newline="") as f:
        index = {Path(r["file"]).stem: r for r in csv.DictReader(f)}
    rows = []
    for world, rs in sorted(runs.items()):
        if world not in index:
            raise PathplanError(f"{index_csv}: no row for world {world!r} of {summary_csv}")
        row: dict = {"world": world, "seeds": len(rs), **{m: float(index[world][m]) for m in METRICS}}
        for key in ("R_before", "R_last", "gain", "collision_rate"):
            v = np.array([float(r[key]) for r in rs])
            row[key] = float(v.mean())
            row[f"{key}_se"] = float(v.std(ddof=1) / np.sqrt(len(v))) if len(v) > 1 else 0.0
        row["improves"] = row["gain"] > 2 * row["gain_se"] and row["gain"] > 0
        for key, col in (("arrival_time", "arrival_time_last"), ("arrival_time_untuned", "arrival_time_before")):
            times = [float(r[col]) for r in rs if r.get(col) not in (None, "")]
            row[key] = float(np.mean(times)) if times else None  # over the seeds with any arrival
        row["lower_bound"] = _bound(index_csv.parent / index[world]["file"])
        rows.append(row)
    return rows


def _untuned(sweep_dir: Path, r: dict) -> float | None:
    """A run's mean arrival time at the initial weights (``before.json``'s), None if it is gone or none arrived."""
    import json

    dirs = [Path(r["run_dir"])] if r.get("run_dir") else []
    for d in [*dirs, sweep_dir / r["name"]]:
        try:
            return json.loads((d / "before.json").read_text()).get("mean_arrival_time")
        except (OSError, ValueError, AttributeError):
            continue
    return None


def _bound(world_file: Path) -> int | None:
    """The world's fewest steps to arrive on the candidate lattice (``worldgen.lattice.arrival_bound``)."""
    from pathplan_cli.config import load_world
    from pathplan_cli.worldgen.lattice import arrival_bound

    return arrival_bound(load_world(str(world_file)))


def rank_correlation(x: np.ndarray, y: np.ndarray) -> float:
    """Spearman's rho (ranks by argsort of argsort; ties are rare in these continuous metrics)."""
    rx, ry = np.argsort(np.argsort(x)), np.argsort(np.argsort(y))
    return float(np.corrcoef(rx, ry)[0, 1])


def markdown(rows: list[dict]) -> str:
    """The answer in numbers: how many worlds improve, the gain's quartiles, its rank correlation with difficulty."""
    gain = np.array([r["gain"] for r in rows])
    q1, med, q3 = np.percentile(gain, [25, 50, 75])
    up = sum(r["improves"] for r in rows)
    down = sum(r["gain"] < -2 * r["gain_se"] for r in rows)
    lines = [
        f"Worlds: {len(rows)}; seeds per world: {min(r['seeds'] for r in rows)}-{max(r['seeds'] for r in rows)}.",
        "",
        f"- learning raises mean R (gain > 2 standard errors over seeds) on **{up} of {len(rows)}** worlds; "
        f"it lowers it on {down}; the rest are within noise.",
        f"- it raises it by at least {MATERIAL} (5 % of R's range of 10) on {sum(g >= MATERIAL for g in gain)} worlds.",
        f"- gain in mean R (R_last - R_before), over worlds: median {med:.2f}, quartiles {q1:.2f} .. {q3:.2f}, "
        f"range {gain.min():.2f} .. {gain.max():.2f}.",
        f"- headroom: the gain's rank correlation with R_before is "
        f"{rank_correlation(np.array([r['R_before'] for r in rows]), gain):+.2f} "
        f"({sum(r['R_before'] >= 9.5 for r in rows)} worlds start at R_before >= 9.5 of a maximum of 10).",
        "",
        "| difficulty metric | Spearman rank correlation with the gain |",
        "| --- | --- |",
    ]
    for m in METRICS:
        lines.append(f"| {m} | {rank_correlation(np.array([r[m] for r in rows]), gain):+.2f} |")
    lines += [
        "",
        "| world | difficulty rank | density | tortuosity | R_before | R_last | gain ± se | collision rate "
        "| arrival time, untuned | arrival time, last window | lower bound |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in sorted(rows, key=lambda r: r["difficulty_rank"]):
        lines.append(
            f"| {r['world']} | {r['difficulty_rank']:.0f} | {r['density']:.3f} | {r['tortuosity']:.3f} | "
            f"{r['R_before']:.2f} | {r['R_last']:.2f} | {r['gain']:+.2f} ± {r['gain_se']:.2f} | "
            f"{r['collision_rate']:.3f} | {_num(r['arrival_time_untuned'])} | {_num(r['arrival_time'])} | "
            f"{_num(r['lower_bound'])} |"
        )
    return "\n".join(lines) + "\n"


def _num(x) -> str:
    return "-" if x is None else (f"{x:.1f}" if isinstance(x, float) else str(x))


def figure(rows: list[dict], png: Path) -> Path:
    """Gain per world against its difficulty rank, with standard-error bars; R before and after beside it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rank = np.array([r["difficulty_rank"] for r in rows])
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    a.errorbar(rank, [r["gain"] for r in rows], yerr=[2 * r["gain_se"] for r in rows], fmt="o", ms=4, capsize=2)
    a.axhline(0, color="0.5", lw=0.8)
    a.set_xlabel("difficulty rank (0 = easiest)")
    a.set_ylabel("gain in mean R (± 2 se over seeds)")
    a.set_title("Learning gain per world")
    b.scatter([r["R_before"] for r in rows], [r["R_last"] for r in rows], c=rank, cmap="viridis", s=18)
    lim = [0, 10]
    b.plot(lim, lim, color="0.5", lw=0.8)
    b.set_xlabel("mean R before learning")
    b.set_ylabel("mean R, last window")
    b.set_title("Before vs after (colour: difficulty rank)")
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return png


HEAD = """# Learning on the generated suite: does the paper's method generalise?

`experiments/sweeps/suite.yaml` learns with the paper's rule and constants on
every world of `worlds/suite/` (50 worlds made by `pathplan worlds generate`,
see [world-suite.md](world-suite.md)), seeds 0, 1 and 2, {episodes:,} episodes
per run. For each run, `R_before` is the mean R of the stochastic policy at the
initial weights b = (1, 1, 1) over 10,000 episodes without learning, and
`R_last` the mean of the last 10,000 learning episodes; the gain is their
difference, averaged over the seeds of a world.

Made by:

    .venv/bin/pathplan sweep experiments/sweeps/suite.yaml --out runs/suite --workers 2
    .venv/bin/pathplan report suite runs/suite

{note}

![gain per world](suite-gain.png)

"""


def document(rows: list[dict], episodes: int, note: str = "") -> str:
    """docs/suite-results.md: what was run, how, then :func:`markdown`."""
    return HEAD.format(episodes=episodes, note=note) + markdown(rows)


def episodes_of(summary_csv: Path) -> int:
    """The most episodes of a done run in a sweep's ``summary.csv``."""
    with open(summary_csv, newline="") as f:
        eps = [int(float(r["episodes"])) for r in csv.DictReader(f) if r["status"] == "done" and r.get("episodes")]
    if not eps:
        raise PathplanError(f"{summary_csv}: no finished run")
    return max(eps)
