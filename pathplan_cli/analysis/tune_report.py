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

from pathplan_cli.errors import PathplanError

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


# ---------------------------------------------------------------------- a study of tunes (docs/tuning.md)
def records(out: Path) -> list[dict]:
    """Every finished tune under a study's ``out`` (``pathplan_cli.runs.tune_study``'s layout)."""
    import json

    recs = []
    for f in sorted(out.rglob("result.json")):
        doc = json.loads(f.read_text())
        rel = f.parent.relative_to(out).parts
        worlds = "/".join(rel[:-2]) if doc["method"] != "fixed" else "/".join(rel[:-1])
        recs.append(
            {
                "worlds": worlds,
                "budget": doc["budget"] if doc["method"] != "fixed" else 0,
                "method": doc["method"],
                "seed": doc["seed"],
                "R": doc["holdout"]["R"],
                "se": doc["holdout"]["se"],
                "weights": doc["weights"],
                "wall": doc["wall_seconds"],
                "curve": read_holdout(f.parent / "holdout.csv"),
                "dir": f.parent,
                "collision": doc["holdout"].get("collision_rate"),
                "arrival": doc["holdout"].get("arrival_rate"),
                "holdout": (doc["holdout"]["episodes_per_world"], doc["holdout"]["seed"]),
            }
        )
    return recs


def fill_rates(recs: list[dict], out: Path) -> None:
    """Held-out collision and arrival rates of tunes made before result.json held them: the same
    held-out episodes scored again (cached in OUT/rates.json)."""
    import json

    from pathplan_cli import config
    from pathplan_cli.learn.scoring import Worlds

    path = out / "rates.json"
    cache = json.loads(path.read_text()) if path.exists() else {}
    worlds: dict[str, Worlds] = {}
    for r in recs:
        if r["collision"] is not None:
            continue
        key = str(r["dir"].relative_to(out))
        if key not in cache:
            if r["worlds"] not in worlds:
                files = sorted((r["dir"] / "worlds").glob("*.yaml"))
                e = config.load_experiment(r["dir"] / "experiment.yaml")
                worlds[r["worlds"]] = Worlds([config.load_world(f) for f in files], e)
            n, seed = r["holdout"]
            s = worlds[r["worlds"]].score(np.asarray(r["weights"]), n, seed)
            if abs(s.mean - r["R"]) > 0:
                raise PathplanError(f"{key}: held-out R {s.mean} scored again, {r['R']} in result.json")
            cache[key] = [s.collision_rate, s.arrival_rate]
            path.write_text(json.dumps(cache))
        r["collision"], r["arrival"] = cache[key]


def failures(recs: list[dict]) -> list[str]:
    """Tunes whose returned weights score below the untuned weights beyond 2 s.e., or whose weights left (0, inf)."""
    fixed = {(r["worlds"], r["seed"]): r for r in recs if r["method"] == "fixed"}
    out = []
    for r in recs:
        f = fixed.get((r["worlds"], r["seed"]))
        if r["method"] == "fixed" or f is None:
            continue
        w = np.asarray(r["weights"])
        bad = []
        if not np.isfinite(w).all() or (w <= 0).any():
            bad.append("a weight left (0, inf)")
        if r["R"] < f["R"] - 2 * np.hypot(r["se"], f["se"]):
            bad.append(f"held-out R {r['R']:.3f} below the untuned {f['R']:.3f}")
        if bad:
            ws = ", ".join(f"{x:.3g}" for x in w)
            out.append(
                f"| {r['worlds']} | {r['budget']:,} | {r['method']} | {r['seed']} | b = ({ws}) | {'; '.join(bad)} |"
            )
    return out


def alone_table(recs: list[dict], methods: tuple[str, ...], prefix: str = "alone/") -> str:
    """Each world alone: per method, the mean over worlds of the seed-mean held-out R, on how many
    worlds it is the best tuner (within 0.02 of the best: ties count for each), its collision rate."""
    alone = [r for r in recs if r["worlds"].startswith(prefix)]
    worlds = sorted({r["worlds"] for r in alone})
    every = ["fixed", *methods]

    def mean(w: str, m: str, key: str = "R") -> float:
        return float(np.mean([r[key] for r in alone if r["worlds"] == w and r["method"] == m] or [np.nan]))

    top = {w: max(mean(w, m) for m in methods) for w in worlds}
    lines = [
        f"| method | mean over the {len(worlds)} worlds of held-out R (seed means) | worlds where it is the best tuner (ties: each) "
        "| worlds where it beats fixed by > 0.1 | held-out collision rate (mean) | arrival rate (mean) |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for m in every:
        vals = [mean(w, m) for w in worlds]
        wins = sum(mean(w, m) >= top[w] - 0.02 for w in worlds) if m != "fixed" else "-"
        gain = sum(mean(w, m) > mean(w, "fixed") + 0.1 for w in worlds) if m != "fixed" else "-"
        coll = np.nanmean([mean(w, m, "collision") for w in worlds])
        arr = np.nanmean([mean(w, m, "arrival") for w in worlds])
        lines.append(f"| {m} | {np.nanmean(vals):.3f} | {wins} | {gain} | {coll:.0%} | {arr:.0%} |")
    per = [
        "",
        "Per world: held-out R (seed mean), and in brackets the collision rate; bold: within 0.02 of the best tuner.",
        "",
        "| world | " + " | ".join(every) + " |",
        "| --- |" + " --- |" * len(every),
    ]
    for w in worlds:
        cells = []
        for m in every:
            c = f"{mean(w, m):.2f} ({mean(w, m, 'collision'):.0%})"
            cells.append(f"**{c}**" if m != "fixed" and mean(w, m) >= top[w] - 0.02 else c)
        per.append(f"| {w.removeprefix(prefix)} | " + " | ".join(cells) + " |")
    return "\n".join(lines + per) + "\n"


def weights_table(recs: list[dict], methods: tuple[str, ...]) -> str:
    """The returned weights, mean over seeds (min-max), per budget and method."""
    lines = ["| budget | method | b1 | b2 | b3 |", "| --- | --- | --- | --- | --- |"]
    keys = sorted({(r["budget"], ("fixed", *methods).index(r["method"]), r["method"]) for r in recs})
    for budget, _, m in keys:
        w = np.array([r["weights"] for r in recs if r["budget"] == budget and r["method"] == m])
        cells = [f"{w[:, k].mean():.3g} ({w[:, k].min():.3g}–{w[:, k].max():.3g})" for k in range(3)]
        lines.append(f"| {budget:,} | {m} | " + " | ".join(cells) + " |")
    return "Returned weights, mean over seeds (min–max):\n\n" + "\n".join(lines) + "\n"


def study_document(
    recs: list[dict], groups: list[str], methods: tuple[str, ...], docs: Path, footer: str, alone: str | None
) -> tuple[str, list[Path]]:
    """docs/tuning.md's block: per set of worlds tuned together the table, the weights and the curve
    figures (written into ``docs``), each world alone (cases whose folder is ``alone``), the failures."""
    parts, files = [], []
    order = ("fixed", *methods)
    for worlds in groups:
        rs = [r for r in recs if r["worlds"] == worlds]
        if not rs:
            continue
        fixed = [r for r in rs if r["method"] == "fixed"]
        tuned = [r for r in rs if r["method"] != "fixed"]
        rows = summary_rows(tuned + fixed)
        rows.sort(key=lambda r: (r["budget"], order.index(r["method"])))
        parts.append(f"### {worlds}\n\n" + markdown(rows) + "\n" + weights_table(tuned + fixed, methods))
        for budget in sorted({r["budget"] for r in tuned}):
            curves = {m: [r["curve"] for r in tuned if r["budget"] == budget and r["method"] == m] for m in methods}
            curves = {m: c for m, c in curves.items() if c}
            curves["fixed"] = [r["curve"] for r in fixed]
            png = docs / f"tuning-{worlds}-{budget}.png"
            files.append(curve_figure(curves, png, title=f"{worlds}, budget {budget:,} episodes", budget=budget))
            parts.append(f"![{worlds}, budget {budget:,}]({png.name})\n")
    if alone is not None and any(r["worlds"].startswith(f"{alone}/") for r in recs):
        n = len({r["worlds"] for r in recs if r["worlds"].startswith(f"{alone}/")})
        budgets = sorted({r["budget"] for r in recs if r["worlds"].startswith(f"{alone}/") and r["budget"]})
        parts.append(
            f"### Each of the {n} suite worlds alone, budget {', '.join(f'{b:,}' for b in budgets)}\n\n"
            + alone_table(recs, methods, f"{alone}/")
        )
    fails = failures(recs)
    parts.append(
        "### Tunes that failed (returned weights worse than untuned beyond 2 s.e., or a weight out of (0, inf))\n\n"
        + (
            "| worlds | budget | method | seed | returned | why |\n| --- | --- | --- | --- | --- | --- |\n"
            + "\n".join(fails)
            + "\n"
            if fails
            else "none\n"
        )
    )
    parts.append(footer)
    return "\n".join(parts), files
