"""A sweep's results: ``summary.csv`` (one row per run), ``summary.md`` and three figures.

Every number is read back from the run directories (log, ``weights.json``,
``before.json``, a team's ``after.json``), so the summary of a sweep interrupted and resumed is the
summary of one never interrupted. Figures: learning curves per setting with a
band over seeds (one panel per world), the last window's mean R against each
swept key, and R before and after learning per world.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pathplan_cli.analysis.stats import window_means
from pathplan_cli.baselines.orca import RUN_FILE
from pathplan_cli.errors import PathplanError

SEED = "learning.seed"
MAX_PANELS = 12
COLUMNS = [
    "status", "episodes", "b1", "b2", "b3", "R_before", "R_first", "R_last", "R_time_last", "R_dist_last",
    "gain", "collision_rate", "arrival_rate", "arrival_time_last", "wall_seconds", "error", "run_dir",
]  # fmt: skip
TEAM_STATS = {
    "R": "R", "success": "success_rate", "robot_robot": "robot_robot_collision_rate",
    "robot_obstacle": "robot_obstacle_collision_rate", "all_arrived": "all_arrived_rate", "makespan": "makespan",
    "min_distance": "min_inter_robot_distance",
}  # fmt: skip
"""A team's columns (``<short>_before``, ``<short>_after``) -> its key in ``before.json``/``after.json``'s ``team``."""
TEAM_LABELS = {
    "R": "R", "success": "success", "robot_robot": "robot-robot coll.", "robot_obstacle": "robot-obstacle coll.",
    "all_arrived": "all arrive", "makespan": "makespan", "min_distance": "min distance",
}  # fmt: skip


def columns(team: bool) -> list[str]:
    """``summary.csv``'s columns after the swept keys; a sweep with a team world adds the interaction
    weights after ``b3`` and the team's metrics before and after learning (:data:`TEAM_STATS`)."""
    if not team:
        return COLUMNS
    j, i = COLUMNS.index("b3") + 1, COLUMNS.index("wall_seconds")
    metrics = [f"{k}_{when}" for k in TEAM_STATS for when in ("before", "after") if f"{k}_{when}" != "R_before"]
    return [*COLUMNS[:j], "b_rep", "b_att", *COLUMNS[j:i], *metrics, *COLUMNS[i:]]


@dataclass
class RunRecord:
    """One run of a sweep as the driver knows it. ``status``: done, interrupted, failed or pending."""

    name: str
    world: str
    params: dict[str, Any]
    run_dir: Path
    status: str
    error: str = ""


def _json(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def _weight_columns(run_dir: Path) -> list[str]:
    """The columns of a run's weights: ``b1, b2, b3``, then ``b_rep``, ``b_att`` as its experiment has them."""
    from pathplan_cli.config import load_experiment

    try:
        terms = load_experiment(run_dir / "experiment.yaml").objective.interaction_terms()
    except PathplanError:
        terms = []  # unreadable inputs: the paper's three, the run's error says why
    return ["b1", "b2", "b3", *(f"b_{name}" for name, _ in terms)]


def run_row(rec: RunRecord, window: int) -> tuple[dict[str, Any], np.ndarray | None]:
    """The summary row of one run and its learning curve (window means of R), None without a log."""
    from pathplan_cli.runlog import read_log

    row: dict[str, Any] = {"status": rec.status, "error": rec.error, "run_dir": str(rec.run_dir)}
    w = _json(rec.run_dir / "weights.json") or _json(rec.run_dir / RUN_FILE) or {}  # ORCA: no weights
    row["episodes"] = w.get("episodes")
    row["wall_seconds"] = w.get("wall_seconds")
    for name, b in zip(_weight_columns(rec.run_dir), w.get("final") or []):  # per-robot weights: robot 0's row
        row[name] = b
    before = _json(rec.run_dir / "before.json")
    if before is not None and "team" in before:  # a team: its metrics before and after learning
        after = _json(rec.run_dir / "after.json") or {}
        for short, key in TEAM_STATS.items():
            row[f"{short}_before"] = before["team"][key]
            row[f"{short}_after"] = after.get("team", {}).get(key)
        row["team"] = True
    else:
        row["R_before"] = before["R"]["mean"] if before else None
    curve = None
    if w.get("episodes"):
        try:
            log = read_log(rec.run_dir)
        except PathplanError as err:
            row["error"] = row["error"] or str(err)
            log = None
        if log is not None and len(log):
            last = slice(-window, None)
            row["R_first"] = float(log.R[:window].mean())
            row["R_last"] = float(log.R[last].mean())
            row["R_time_last"] = float(log.R_time[last].mean())
            row["R_dist_last"] = float(log.R_dist[last].mean())
            row["collision_rate"] = float((log.n_collisions[last] > 0).mean())
            row["arrival_rate"] = float(log.arrived[last].mean())
            arrived = log.arrived[last]  # the mean arrival time of the last window's arrivals
            row["arrival_time_last"] = float(log.steps[last][arrived].mean()) if arrived.any() else None
            curve = window_means(log.R, window)[1]
    if row.get("R_last") is not None and row["R_before"] is not None and w.get("planner") != "orca":
        row["gain"] = row["R_last"] - row["R_before"]  # ORCA learns nothing: no gain
    return row, curve


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return "" if math.isnan(v) else f"{v:.6g}"
    if isinstance(v, list | tuple):
        return ",".join(_cell(x) for x in v)
    return str(v)


def _setting(rec: RunRecord, keys: list[str]) -> str:
    """The run's parameters other than the seed: runs of one setting differ only in their seed."""
    return " ".join(f"{k.split('.')[-1]}={_cell(rec.params[k])}" for k in keys if k != SEED) or "base"


def _some(xs: list) -> str:
    """:func:`_ms` over the values there are, saying how many runs had one when some had none."""
    have = [x for x in xs if x is not None]
    return _ms(have) + (f" ({len(have)} of {len(xs)} runs)" if have and len(have) < len(xs) else "")


def _ms(xs: list[float]) -> str:
    xs = [x for x in xs if x is not None]
    if not xs:
        return ""
    return f"{np.mean(xs):.3f} ± {np.std(xs, ddof=1):.3f}" if len(xs) > 1 else f"{xs[0]:.3f}"


def markdown(keys: list[str], recs: list[RunRecord], rows: list[dict], window: int) -> str:
    counts = {s: sum(r.status == s for r in recs) for s in ("done", "interrupted", "failed")}
    orca = bool(recs) and all((r.run_dir / RUN_FILE).is_file() for r in recs if r.status == "done")
    lines = [
        "# Sweep summary",
        "",
        f"{len(recs)} runs: " + ", ".join(f"{n} {s}" for s, n in counts.items() if n) + ".",
        "ORCA evaluations (planner: orca), no learning: R_before and R_last are the mean R of each point's "
        "ORCA episodes, one evaluation; no gain."
        if orca
        else f"R_before: the stochastic policy at the initial weights ({window:,} episodes, no learning); "
        f"R_last: the mean of the last {window:,} learning episodes; gain = R_last - R_before.",
        "",
        "| world | setting | runs | R_before | R_last | gain | collision rate | arrival rate |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    groups: dict[tuple[str, str], list[int]] = {}
    for i, r in enumerate(recs):
        groups.setdefault((r.world, _setting(r, keys)), []).append(i)
    stats = ("R_before", "R_last", "gain", "collision_rate", "arrival_rate")
    for (world, setting), idx in groups.items():
        cells = [_ms([rows[i].get(k) for i in idx]) for k in stats]
        lines.append(f"| {world} | {setting} | {len(idx)} | " + " | ".join(cells) + " |")
    teams = {key: idx for key, idx in groups.items() if any(rows[i].get("team") for i in idx)}
    if teams:
        names = list(TEAM_LABELS.values())
        lines += [
            "",
            "## Teams",
            "",
            "The team's metrics of each point's ORCA episodes, seeded with its seed (what `pathplan evaluate WORLD "
            "--planner orca --episodes N --seed S` reports), before and after alike: ORCA learns nothing; mean ± sd "
            "over the setting's runs."
            if orca
            else f"The team's metrics before -> after learning: the stochastic team at the initial and at the learned "
            f"weights, {window:,} episodes each, seeded with the run's seed (what `pathplan evaluate --from RUN "
            f"--episodes {window}` reports); mean ± sd over the setting's runs.",
            "",
            "| world | setting | runs | " + " | ".join(names) + " |",
            "| --- | --- | --- | " + " | ".join("---" for _ in names) + " |",
        ]
        for (world, setting), idx in teams.items():
            cells = [
                f"{_some([rows[i].get(f'{k}_before') for i in idx])} → {_some([rows[i].get(f'{k}_after') for i in idx])}"
                for k in TEAM_LABELS
            ]
            lines.append(f"| {world} | {setting} | {len(idx)} | " + " | ".join(cells) + " |")
    bad = [(r, row) for r, row in zip(recs, rows) if r.status != "done"]
    if bad:
        lines += ["", "## Runs not finished", "", "| run | status | error |", "| --- | --- | --- |"]
        lines += [f"| {r.name} | {r.status} | {row.get('error') or ''} |" for r, row in bad]
    figs = ("fig_curves.png", "fig_final_R.png", "fig_worlds.png")
    lines += ["", "## Figures", ""] + [f"![{f}]({f})" for f in figs]
    return "\n".join(lines) + "\n"


def write(out: Path, keys: list[str], recs: list[RunRecord], window: int, plots: bool = True) -> list[Path]:
    """Write ``summary.csv``, ``summary.md`` and (``plots``) the figures into ``out``; return the files."""
    rows, curves = zip(*(run_row(r, window) for r in recs)) if recs else ((), ())
    cols = columns(any(row.get("team") for row in rows))
    try:
        with open(out / "summary.csv", "w", newline="", encoding="utf-8") as f:
            wr = csv.writer(f)
            wr.writerow(["name", "world", *keys, *cols])
            for r, row in zip(recs, rows):
                wr.writerow([r.name, r.world, *(_cell(r.params[k]) for k in keys), *(_cell(row.get(c)) for c in cols)])
        (out / "summary.md").write_text(markdown(keys, recs, list(rows), window), encoding="utf-8")
    except OSError as err:
        raise PathplanError(f"{out}: cannot write the summary ({err.strerror or err})") from None
    files = [out / "summary.csv", out / "summary.md"]
    if plots and any(c is not None for c in curves):
        files += figures(out, keys, recs, list(rows), list(curves), window)
    return files


# ---------------------------------------------------------------------- figures
def _grid(n: int, width: float = 4.0, height: float = 3.0, min_width: float = 0.0, layout: str | None = None):
    import matplotlib.pyplot as plt

    cols = min(n, 4)
    rows = math.ceil(n / cols)
    size = (max(width * cols, min_width), height * rows)
    fig, axes = plt.subplots(rows, cols, figsize=size, squeeze=False, sharey=True, layout=layout)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    return fig, list(axes.flat)


def figures(out: Path, keys, recs, rows, curves, window: int) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    from pathplan_cli.analysis.plots import _save

    worlds = list(dict.fromkeys(r.world for r in recs))
    shown = worlds[:MAX_PANELS]
    fig, axes = _grid(len(shown))
    for ax, world in zip(axes, shown):
        groups: dict[str, list[np.ndarray]] = {}
        for r, c in zip(recs, curves):
            if r.world == world and c is not None and len(c):
                groups.setdefault(_setting(r, keys), []).append(c)
        for setting, cs in groups.items():
            n = min(len(c) for c in cs)
            a = np.array([c[:n] for c in cs])
            x = (np.arange(n) + 0.5) * window
            (line,) = ax.plot(x, a.mean(axis=0), lw=1.2, label=f"{setting} ({len(cs)} seeds)")
            if len(cs) > 1:
                ax.fill_between(x, a.min(axis=0), a.max(axis=0), color=line.get_color(), alpha=0.2, lw=0)
        ax.set_title(world, fontsize=10)
        ax.set_xlabel("episode")
        if groups:  # a world none of whose runs has a curve yet has no legend
            ax.legend(fontsize=8)
    axes[0].set_ylabel(f"mean R per {window:,} episodes")
    more = f" (first {MAX_PANELS} of {len(worlds)} worlds)" if len(worlds) > MAX_PANELS else ""
    fig.suptitle("Learning curves, band: min-max over seeds" + more)
    fig.tight_layout()
    files = [_save(fig, out / "fig_curves.png")]

    files.append(_save(_final_R(keys, recs, rows, worlds, window), out / "fig_final_R.png"))

    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, max(3, 0.3 * len(worlds) + 1)))
    for j, world in enumerate(worlds):
        sel = [row for r, row in zip(recs, rows) if r.world == world]
        for k, (key, color) in enumerate((("R_before", "tab:gray"), ("R_last", "tab:green"))):
            ys = [row[key] for row in sel if row.get(key) is not None]
            if ys:
                ax.errorbar(np.mean(ys), j + 0.15 * (k - 0.5), xerr=np.std(ys), fmt="o", color=color, ms=4,
                            label=("before learning", "last window")[k] if j == 0 else None)  # fmt: skip
    ax.set_yticks(range(len(worlds)), worlds, fontsize=7)
    ax.set_xlabel("mean R (± sd over the world's runs)")
    ax.legend(fontsize=7)
    ax.set_title("Per world: R before learning and in the last window")
    fig.tight_layout()
    files.append(_save(fig, out / "fig_worlds.png"))
    return files


def _final_R(keys, recs, rows, worlds: list[str], window: int):
    """Final R of every run against each swept key: a dot per run, coloured by world (a legend names
    them, up to 10 worlds; more are drawn in one colour), a bar at the mean."""
    coloured = len(worlds) <= 10
    fig, axes = _grid(len(keys), width=4.5, height=3.6, min_width=8.0, layout="constrained")
    for ax, key in zip(axes, keys):
        labels = list(dict.fromkeys(_cell(r.params[key]) for r in recs))
        for j, lab in enumerate(labels):
            at = [(r.world, row.get("R_last")) for r, row in zip(recs, rows) if _cell(r.params[key]) == lab]
            at = [(w, y) for w, y in at if y is not None]
            colors = [f"C{worlds.index(w)}" if coloured else "0.35" for w, _ in at]
            ax.scatter(np.full(len(at), j), [y for _, y in at], s=18, alpha=0.7, c=colors)
            if at:
                ax.scatter([j], [np.mean([y for _, y in at])], marker="_", s=400, color="black")
        long = len(labels) > 6 or max(map(len, labels), default=0) > 6
        ax.set_xticks(
            range(len(labels)), labels, fontsize=9, rotation=30 if long else 0, ha="right" if long else "center"
        )
        ax.set_xlim(-0.5, len(labels) - 0.5)
        ax.set_xlabel(key, fontsize=10)
    axes[0].set_ylabel(f"mean R, last {window:,} episodes")
    if coloured:
        handles = [axes[0].scatter([], [], s=18, color=f"C{i}", label=w) for i, w in enumerate(worlds)]
        fig.legend(handles=handles, loc="outside right center", fontsize=9, title="world", title_fontsize=9)
        dots = "dots: runs, coloured by world"
    else:
        dots = f"dots: runs of all {len(worlds)} worlds"
    fig.suptitle(f"Final R against each swept key\n({dots}; bar: mean over the runs)", fontsize=11)
    return fig


def finished_rows(out: Path) -> list[dict[str, str]]:
    """The rows of the finished sweep's ``summary.csv`` in ``out``; refused unless every run is done."""
    try:
        with open(out / "summary.csv", newline="", encoding="utf-8") as f:
            rows = list(csv.DictReader(f))
    except OSError as err:
        raise PathplanError(f"{out}: no summary.csv of a finished sweep ({err.strerror or err})") from None
    bad = [r["name"] for r in rows if r.get("status") != "done"]
    if bad or not rows:
        raise PathplanError(f"{out}: runs not finished: {', '.join(bad) or 'none run'}; run the sweep again first")
    return rows
