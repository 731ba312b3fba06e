"""Rich tables for every command: plain data in, renderables out (no I/O, no computation)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from rich import box
from rich.table import Table

Rows = Iterable[tuple[str, str]]


def fmt(x: float | None, nd: int = 2) -> str:
    """``x`` to ``nd`` decimals; ``-`` for None, ``inf``/``nan`` as such."""
    if x is None:
        return "-"
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    return f"{x:.{nd}f}"


def pt(v: Sequence[float]) -> str:
    """A point as ``x,y``."""
    return ",".join(f"{float(a):g}" for a in v)


def vec(v: Sequence[float]) -> str:
    """A vector as ``(a, b, c)``."""
    return "(" + ", ".join(f"{float(a):g}" for a in v) + ")"


def _pairs(title: str, rows: Rows) -> Table:
    t = Table(title=title, show_header=False)
    t.add_column(style="bold")
    t.add_column()
    for k, v in rows:
        t.add_row(k, v)
    return t


def worlds_tables(worlds: Iterable[tuple[str, Any]], experiments: Iterable[tuple[str, Any]]) -> list[Table]:
    """The bundled worlds and experiments, from ``(name, model)`` pairs."""
    wt = Table(title="Bundled worlds")
    for col in ("name", "arena"):
        wt.add_column(col)
    wt.add_column("obstacles", justify="right")
    wt.add_column("description")
    for name, w in worlds:
        wt.add_row(name, f"{w.arena.width:g} x {w.arena.height:g}", str(len(w.obstacles)), w.description)
    et = Table(title="Bundled experiments")
    et.add_column("name")
    et.add_column("description")
    for name, e in experiments:
        et.add_row(name, e.description)
    return [wt, et]


def episode_table(title: str, ep: Mapping[str, Any], before: Rows = (), after: Rows = ()) -> Table:
    """One episode's outcome (``plan``, ``replay --episode``).

    ``ep``: ``arrived``, ``arrival_time``, ``trajectory``, ``collision_steps``,
    ``min_clearance``, ``R``, ``R_time``, ``R_dist``; ``before``/``after``: extra rows.
    """
    steps = len(ep["trajectory"]) - 1
    arrived = f"yes, at t = {ep['arrival_time']}" if ep["arrived"] else f"no (timeout after {steps} steps)"
    rows = [
        *before,
        ("arrived", arrived),
        ("collisions", ", ".join(f"t = {s}" for s in ep["collision_steps"]) or "none"),
        ("min clearance", fmt(ep["min_clearance"])),
        ("R = c1 R_time + c2 R_dist", f"{ep['R']:.3f}  (R_time {ep['R_time']:.3f}, R_dist {ep['R_dist']:.3f})"),
        *after,
    ]
    return _pairs(title, rows)


def _path(trajectory: Sequence[Sequence[float]]) -> tuple[str, str]:
    return ("path", " ".join(pt(p) for p in trajectory))


def _pairs_text(collision_pairs: Iterable[Mapping[str, Any]]) -> str:
    return ", ".join(f"{'-'.join(c['robots'])} at t = {c['step']}" for c in collision_pairs) or "none"


def _team_R(doc: Mapping[str, Any], combine: str) -> tuple[str, str]:
    return (team_R(combine), f"{doc['R']:.3f}  (R_time {doc['R_time']:.3f}, R_dist {doc['R_dist']:.3f})")


def logged_episode_tables(
    k: int, ep: Mapping[str, Any], interaction: Sequence[str] = (), combine: str = "mean"
) -> list[Table]:
    """``replay --episode``: a logged episode (``LogData.episode``); a team's, every robot's table and
    the team's. ``interaction``: the names (``rep``, ``att``) of the run's interaction terms;
    ``combine``: the experiment's ``reward.team``."""
    b = ("b before -> after", f"{vec(np.round(ep['b_before'], 5))} -> {vec(np.round(ep['b_after'], 5))}")
    if "robots" not in ep:
        return [episode_table(f"episode {k}", ep, after=[b, _path(ep["trajectory"])])]
    tables = [episode_table(f"episode {k}, robot {r['name']}", r, after=[_path(r["trajectory"])]) for r in ep["robots"]]
    arrived = sum(r["arrived"] for r in ep["robots"])
    extra = dict(zip(("rep", "att"), ep["interaction_b_after"], strict=True))
    rows = [
        ("all arrived", "yes" if ep["arrived"] else f"no ({arrived} of {len(ep['robots'])})"),
        ("robot-robot collisions", _pairs_text(ep["collision_pairs"])),
        ("min inter-robot distance", fmt(ep["min_inter_robot_distance"])),
        _team_R(ep, combine),
        ("b1..b3 before -> after", b[1]),
        *((f"b_{name} after", f"{extra[name]:g}") for name in interaction),
    ]
    return [*tables, _pairs(f"episode {k}, the team", rows)]


STEP_COLUMNS = ("t", "r_t-1", "v_t-1", "E_goal", "E_smth", "E_clsn", "E_v", "alt v", "alt E_v", "pi(v_t-1)")


def steps_table(rows: Iterable[Mapping[str, Any]], temperature: float) -> Table:
    """Per step ``t``: the move ``r_{t-1} -> r_t``, its terms vs the best alternative (``plan --steps``)."""
    st = Table(
        title=f"per step t: the move r_t-1 -> r_t vs the best alternative; pi at T = {temperature:g}",
        caption="* = the move collides: a collision at time t, as in the summary",
        box=box.SIMPLE_HEAD,
        padding=(0, 0),
        pad_edge=False,
        show_edge=False,
    )
    for col in STEP_COLUMNS:
        st.add_column(col, justify="right", min_width=len(col))
    for row in rows:
        st.add_row(
            f"{row['t']}{'*' if row['collision'] else ''}",
            pt(row["position"]),
            pt(row["velocity"]),
            *(f"{row[k]:.1f}" for k in ("E_goal", "E_smth", "E_clsn", "E_v")),
            pt(row["alt_velocity"]),
            f"{row['alt_E_v']:.1f}",
            f"{row['pi']:.2g}",
        )
    return st


def fmt_rate(eps: float) -> str:
    """Episodes per second in at most 4 characters of number: ``35 ep/s``, ``1.2k ep/s``, ``18k ep/s``."""
    if not math.isfinite(eps) or eps < 0:
        return "- ep/s"
    if eps < 9.95:  # thresholds where the rounded value would gain a digit
        return f"{eps:.1f} ep/s"
    if eps < 999.5:
        return f"{eps:.0f} ep/s"
    if eps < 9950:
        return f"{eps / 1000:.1f}k ep/s"
    if eps < 999_500:
        return f"{eps / 1000:.0f}k ep/s"
    return f"{eps / 1e6:.1f}M ep/s"


def fmt_weight(x: float) -> str:
    """One weight in 9 characters: fixed point up to 1e4, scientific beyond (and for tiny ones)."""
    x = float(x)
    if math.isfinite(x) and (x == 0 or 1e-3 <= abs(x) < 1e4):
        return f"{x:9.3f}"
    return f"{x:9.2e}"


def fmt_weights(b: Sequence[float]) -> str:
    """The weights ``b`` at a fixed width (progress bar), whatever their magnitude."""
    return " ".join(fmt_weight(x) for x in b)


def learn_table(run_dir: Path, s: Any) -> Table:
    """The end of ``learn``, from a ``runs.training.RunSummary``."""
    left = "" if s.finished else "  [yellow](stopped early: --resume to continue)[/]"
    rate = s.new_episodes / max(s.session_seconds, 1e-9)
    since = f", resumed at {s.resumed_from:,}" if s.resumed_from else ""
    rows = [
        ("run directory", str(run_dir)),
        ("episodes", f"{s.episodes:,} of {s.total:,}{since}{left}"),
        ("wall time", f"{s.wall_seconds:.1f} s in all ({rate:,.0f} episodes/s this session)"),
        (f"weights b, {s.shown}" if s.shown else "weights b", f"{vec(s.initial)} -> {vec(np.round(s.final, 5))}"),
    ]
    if s.mean_R_first is not None:
        rows.append((f"mean R, first {s.first_n:,} episodes", f"{s.mean_R_first:.3f}"))
    last = min(s.new_episodes, 10_000)
    rows.append((f"mean R, last {last:,} episodes", f"{s.mean_R_last:.3f}"))
    rows.append(("episodes with a collision", f"{s.collision_episodes:,} of {s.episodes:,}"))
    rows += [("[yellow]warning", msg) for msg in s.warnings]
    return _pairs(f"learn: {run_dir.name}", rows)


def evaluate_table(result: Mapping[str, Any], columns: Sequence[str]) -> Table:
    """``evaluate``: one column per weight vector, deterministic path then stochastic statistics."""
    e = result
    det = [e[n]["deterministic"] for n in columns]
    sto = [e[n]["stochastic"] for n in columns]
    seed = sto[0]["seed"]
    t = Table(title=f"evaluate: {e['world']} (T = {e['temperature']:g}, {e['episodes']:,} episodes, seed {seed})")
    t.add_column("")
    for name in columns:
        t.add_column(name, justify="right")
    t.add_row("weights b", *[vec(e[n]["weights"]) if e[n]["weights"] is not None else "none" for n in columns])
    t.add_section()
    t.add_row("[bold]deterministic path", *[""] * len(columns))
    t.add_row("arrival time", *[str(d["arrival_time"] or "timeout") for d in det])
    t.add_row("collision times", *[", ".join(map(str, d["collision_steps"])) or "none" for d in det])
    t.add_row("min clearance", *[fmt(d["min_clearance"]) for d in det])
    t.add_row("R (R_time, R_dist)", *[f"{d['R']:.2f} ({d['R_time']:.2f}, {d['R_dist']:.2f})" for d in det])
    t.add_section()
    t.add_row("[bold]stochastic policy", *[""] * len(columns))
    for k in ("R", "R_time", "R_dist", "min_clearance"):
        t.add_row(f"{k} mean ± sd", *[f"{s[k]['mean']:.3f} ± {s[k]['sd']:.3f}" for s in sto])
    t.add_row("collision rate", *[f"{s['collision_rate']:.3f}" for s in sto])
    t.add_row("arrival rate", *[f"{s['arrival_rate']:.3f}" for s in sto])
    t.add_row("mean arrival time", *[fmt(s["mean_arrival_time"]) for s in sto])
    if "lower_bound" in e:  # the fewest steps on the candidate lattice (worldgen.lattice.arrival_bound)
        t.add_row(
            "arrival time lower bound",
            *[str(e["lower_bound"] if e["lower_bound"] is not None else "none")] * len(columns),
        )
    return t


def replay_table(title: str, summ: Mapping[str, Any], sparkline: str, after: Rows = (), shown: str = "") -> Table:
    """A run's log at a glance, from ``analysis.replay.summary``; ``sparkline``: its curve drawn;
    ``shown``: which row of a weight field the log's ``b`` is (``runs.training.reported_row``)."""
    n = summ["episodes"]
    rows = [
        ("world / experiment", f"{summ['world']} / {summ['experiment']}"),
        ("episodes", f"{n:,}" + (f" ({summ['first']:,} .. {summ['last']:,})" if n else "")),
        ("files", ", ".join(Path(f).name for f in summ["files"])),
    ]
    if summ["wall_duration"]:
        rows.append(("duration", f"{summ['wall_duration']:.1f} s"))
    if n:
        w = summ["window"]
        rows += [
            (f"mean R, first / last {w:,}", f"{summ['first_window_R']:.3f} / {summ['last_window_R']:.3f}"),
            (f"R per {summ['curve_window']:,} episodes", sparkline + "  (0..10)"),
            (
                f"b initial -> final, {shown}" if shown else "b initial -> final",
                f"{vec(summ['b_initial'])} -> {vec(np.round(summ['b_final'], 5))}",
            ),
            (
                f"last {w:,}: arrival / collision rate",
                f"{summ['last_window_arrival_rate']:.3f} / {summ['last_window_collision_rate']:.3f}",
            ),
        ]
    return _pairs(title, [*rows, *after])


def bench_table(loop: Mapping[str, Any], full: Mapping[str, Any] | None, cores: int | None) -> Table:
    """``bench``: the compiled loop, then (if timed) a full learning run with its log."""
    team = loop["robots"] > 1
    steps = f"{loop['mean_steps']:.1f} steps/episode"
    if team:
        steps = f"{loop['robots']} robots, {steps}, {loop['mean_robot_steps']:.1f} robot steps/episode"
    t = Table(title=f"bench: {loop['world']} (K = {loop['K']} candidates, {steps})")
    t.add_column("")
    t.add_column("value", justify="right")
    t.add_column("target", justify="right")
    t.add_row(
        f"loop: episodes/s (best of {loop['repeats']} x {loop['episodes']:,})", f"{loop['episodes_per_s']:,.0f}", ""
    )
    per = "robot step" if team else "step"
    t.add_row(f"loop: µs per {per}", f"{loop['us_per_step']:.2f}", "")
    t.add_row(f"loop: ns per candidate per {per}", f"{loop['ns_per_candidate_step']:.2f}", "" if team else "≤ 4")
    t.add_row("loop: projected 10^6 episodes", f"{loop['projected_s_1e6']:.1f} s", "")
    if full is not None:
        t.add_section()
        t.add_row(f"learn + log: {full['episodes']:,} episodes", f"{full['wall_s']:.2f} s", "")
        t.add_row("learn + log: episodes/s", f"{full['episodes_per_s']:,.0f}", "")
        t.add_row("learn + log: projected 10^6 episodes", f"{full['projected_s_1e6']:.1f} s", "" if team else "≤ 60 s")
        t.add_row("log: bytes per episode", f"{full['bytes_per_episode']:.0f}", "")
    load = "unknown" if loop["load_avg"] is None else f"{loop['load_avg']:.2f}"
    t.caption = f"load average at start: {load}; {cores} cores"
    return t


TEAM_R = {
    "mean": "team R (the mean of the robots' R)",
    "worst": "team R (the worst robot's R)",
    "goal": "team R (0 on a robot-robot contact, else the mean of the robots' R on obstacle clearance)",
}


def team_R(combine: str) -> str:
    """What a team's ``R`` is under the experiment's ``reward.team`` (``mean``, ``worst`` or ``goal``)."""
    return TEAM_R[combine]


def team_table(title: str, doc: Mapping[str, Any], combine: str, before: Rows = (), after: Rows = ()) -> Table:
    """A team episode's outcome (``plan`` on a world with ``robots:``): per robot, then the team;
    ``combine``: the experiment's ``reward.team``."""
    rows = list(before)
    for r in doc["robots"]:
        arrived = f"arrives at t = {r['arrival_time']}" if r["arrived"] else f"no arrival ({r['steps']} steps)"
        hits = ", ".join(f"t = {s}" for s in r["collision_steps"]) or "no obstacle collision"
        rows.append(
            (f"robot {r['name']}", f"{arrived}; {hits}; min clearance {fmt(r['min_clearance'])}; R {r['R']:.3f}")
        )
    pairs = _pairs_text(doc["collision_pairs"])
    rows += [
        (
            "all arrived",
            f"yes, makespan {doc['makespan']}, sum of arrival times {doc['sum_of_arrival_times']}"
            if doc["arrived"]
            else "no",
        ),  # fmt: skip
        ("robot-robot collisions", pairs),
        ("min inter-robot distance", fmt(doc["min_inter_robot_distance"])),
        _team_R(doc, combine),
        *after,
    ]
    return _pairs(title, rows)
