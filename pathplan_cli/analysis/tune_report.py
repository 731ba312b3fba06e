"""Tunes compared: held-out R against episodes used, and the table of methods x budgets.

A *curve* is one tune's ``holdout.csv``: at each checkpoint, the episodes the
method had used and the held-out mean R (and its standard error) of the weights
it held then. The table's "episodes to 95 %" is the first checkpoint at which a
tune's curve reaches 95 % of the best held-out R any tune of the same worlds
returned; checkpoints are 0, 1k, 3k, 10k, 30k, ... episodes, so it is that coarse.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

COLORS = {"reinforce": "C0", "random": "C1", "cma": "C2", "tpe": "C3", "fixed": "0.4"}


def read_holdout(path: Path) -> list[tuple[int, float, float]]:
    """``[(episodes_used, R, se), ...]`` from a tune's ``holdout.csv``."""
    with open(path, encoding="utf-8") as f:
        return [(int(r["episodes_used"]), float(r["R"]), float(r["se"])) for r in csv.DictReader(f)]


def curve_figure(curves: dict[str, list], png: Path, title: str = "", budget: int | None = None) -> Path:
    """Held-out R of the weights held against episodes used, one line per method.

    ``curves[method]``: one curve, or a list of curves (seeds), drawn as their mean
    with a band of +- one sd over seeds at the checkpoints they share; ``fixed``
    (no episodes used) as a horizontal line.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    xmax = budget or max((c[-1][0] for cs in curves.values() for c in _seeds(cs) if c), default=1)
    for method, cs in curves.items():
        cs = _seeds(cs)
        color = COLORS.get(method)
        if method == "fixed":
            R = np.mean([c[-1][1] for c in cs])
            ax.axhline(R, color=color, ls="--", lw=1, label=f"fixed ({R:.2f})")
            continue
        xs = sorted(set.intersection(*(set(p[0] for p in c) for c in cs)))
        ys = np.array([[dict((p[0], p[1]) for p in c)[x] for x in xs] for c in cs])
        positive = [x for x in xs if x > 0] or [xmax or 1]
        xp = np.maximum(xs, min(positive) / 3)  # 0 episodes drawn a third of the first checkpoint, on the log axis
        ax.plot(
            xp, ys.mean(axis=0), marker="o", ms=3, color=color, label=f"{method} ({len(cs)} seed{'s' * (len(cs) > 1)})"
        )
        if len(cs) > 1:
            sd = ys.std(axis=0, ddof=1)
            ax.fill_between(xp, ys.mean(axis=0) - sd, ys.mean(axis=0) + sd, color=color, alpha=0.15, lw=0)
    ax.set_xscale("log")
    ax.set_xlabel("episodes used (first point: 0, before any)")
    ax.set_ylabel("held-out mean R of the weights held")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return png


def _seeds(cs: list) -> list:
    return [cs] if cs and isinstance(cs[0], tuple) else cs


def episodes_to(curve: list[tuple[int, float, float]], target: float) -> int | None:
    """The first checkpoint whose held-out R reaches ``target``; ``None`` if none does."""
    return next((x for x, r, _ in curve if r >= target), None)


def _ms(xs: list[float], digits: int = 2) -> str:
    if not xs:
        return "-"
    if len(xs) == 1:
        return f"{xs[0]:.{digits}f}"
    return f"{np.mean(xs):.{digits}f} ± {np.std(xs, ddof=1):.{digits}f}"


def summary_rows(tunes: list[dict]) -> list[dict]:
    """One row per (worlds, budget, method) from tune records.

    A record: ``worlds``, ``budget``, ``method``, ``seed``, ``R`` (held-out, returned
    weights), ``wall`` [s], ``curve``, optionally ``collision`` and ``arrival`` (held-out rates). "best" is the highest ``R`` of any record of the same worlds.
    """
    best: dict[str, float] = {}
    for t in tunes:
        best[t["worlds"]] = max(best.get(t["worlds"], -np.inf), t["R"])
    groups: dict[tuple, list[dict]] = {}
    for t in tunes:
        groups.setdefault((t["worlds"], t["budget"], t["method"]), []).append(t)
    rows = []
    for (worlds, budget, method), ts in groups.items():
        target = 0.95 * best[worlds]
        hits = [episodes_to(t["curve"], target) for t in ts]
        reached = [h for h in hits if h is not None]
        rows.append(
            {
                "worlds": worlds,
                "budget": budget,
                "method": method,
                "seeds": len(ts),
                "R": [t["R"] for t in ts],
                "best": best[worlds],
                "to95": (int(np.median(reached)) if reached else None, len(reached), len(ts)),
                "wall": [t["wall"] for t in ts],
                "collision": [t["collision"] for t in ts if t.get("collision") is not None],
                "arrival": [t["arrival"] for t in ts if t.get("arrival") is not None],
            }
        )
    return rows


def markdown(rows: list[dict]) -> str:
    """The comparison table: held-out R mean ± sd over seeds, episodes to 95 % of the best, wall time."""
    lines = [
        "| worlds | budget | method | held-out R (mean ± sd over seeds) | collisions, arrivals (held-out, mean) | episodes to 95 % of best (median; seeds reaching) | wall s (mean) |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        med, k, n = r["to95"]
        to95 = f"{med:,} ({k}/{n})" if med is not None else f"not reached (0/{n})"
        budget = f"{r['budget']:,}" if r["method"] != "fixed" else "- (untuned)"
        rates = f"{np.mean(r['collision']):.0%}, {np.mean(r['arrival']):.0%}" if r.get("collision") else "-"
        lines.append(
            f"| {r['worlds']} | {budget} | {r['method']} | {_ms(r['R'])} | {rates} | {to95} | {np.mean(r['wall']):.1f} |"
        )
    return "\n".join(lines) + "\n"
