"""Looking back at a run from its log: a summary, a sparkline, one episode as a GIF, a CSV.

Functions return data or write the file they are given; nothing is printed
(the CLI's ``pathplan replay`` formats the summary).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from pathplan_cli.analysis.stats import window_means
from pathplan_cli.errors import PathplanError
from pathplan_cli.runlog import LogData

SPARKS = "▁▂▃▄▅▆▇█"


def summary(log: LogData, window: int = 10_000, points: int = 40) -> dict:
    """The run at a glance (JSON-ready).

    ``episodes``; ``first``/``last`` episode index; ``wall_duration`` [s] or None;
    ``window`` [episodes] actually used (at most ``len // 10``); ``first_window_R``
    and ``last_window_R``: mean R over the first and last window; ``curve``: mean R
    over ``<= points`` equal windows (for :func:`sparkline`), ``curve_window`` their
    size; ``b_initial``, ``b_final`` (every weight: b1..b3, then a team's b_rep, b_att); arrival
    and collision rates over the last window; ``files`` and ``notes`` from the reader.
    """
    n = len(log)
    out: dict = {
        "episodes": n,
        "files": [str(p) for p in log.files],
        "notes": list(log.notes),
        "wall_duration": log.wall_duration,
        "b_initial": list(log.experiment.objective.initial_weights()),
        "world": log.world.name,
        "experiment": log.experiment.name,
    }
    if n == 0:
        out.update(
            first=None,
            last=None,
            window=0,
            first_window_R=None,
            last_window_R=None,
            curve=[],
            curve_window=0,
            b_final=out["b_initial"],
            last_window_arrival_rate=None,
            last_window_collision_rate=None,
            episodes_per_second=None,
        )
        return out
    w = max(1, min(int(window), n // 10)) if window >= 1 else 1
    cw = max(1, math.ceil(n / max(1, points)))
    _, curve = window_means(log.R, cw)
    last = slice(max(0, n - w), n)
    out.update(
        first=int(log.index[0]),
        last=int(log.index[-1]),
        window=w,
        first_window_R=float(log.R[:w].mean()),
        last_window_R=float(log.R[last].mean()),
        curve=[float(v) for v in curve],
        curve_window=cw,
        b_final=log.final_weights(),
        last_window_arrival_rate=float(log.arrived[last].mean()),
        last_window_collision_rate=float((log.n_collisions[last] > 0).mean()),
        episodes_per_second=(n / log.wall_duration) if log.wall_duration else None,
    )
    return out


def sparkline(values: Sequence[float], lo: float | None = None, hi: float | None = None) -> str:
    """``values`` as block characters ``▁..█`` scaled to ``[lo, hi]`` (default: their range);
    a NaN is a space, a constant series sits at the middle."""
    v = np.asarray(list(values), dtype=float)
    if len(v) == 0:
        return ""
    finite = v[np.isfinite(v)]
    if len(finite) == 0:
        return " " * len(v)
    lo = float(finite.min()) if lo is None else lo
    hi = float(finite.max()) if hi is None else hi
    out = []
    for x in v:
        if not np.isfinite(x):
            out.append(" ")
        elif hi <= lo:
            out.append(SPARKS[len(SPARKS) // 2 - 1])
        else:
            j = int(round((min(max(x, lo), hi) - lo) / (hi - lo) * (len(SPARKS) - 1)))
            out.append(SPARKS[j])
    return "".join(out)


def _tracks(ep: dict) -> tuple[list[tuple[str, np.ndarray, set[int], tuple]], list[tuple[int, int, int]]]:
    """An episode's robots as (name, positions (N_i + 1, 2), obstacle-collision steps, colour), and
    its robot-robot collisions as (i, j, step). One robot is the classic blue one."""
    if "robots" not in ep:  # one robot (a classic world)
        return [("robot", np.asarray(ep["trajectory"], float).reshape(-1, 2), set(ep["collision_steps"]), None)], []
    from pathplan_cli.analysis.team_plots import COLOURS  # robot i in COLOURS[i], as in the team figures

    tracks = [
        (r["name"], np.asarray(r["trajectory"], float).reshape(-1, 2), set(r["collision_steps"]), COLOURS[i % 10])
        for i, r in enumerate(ep["robots"])
    ]
    index = {name: i for i, (name, *_) in enumerate(tracks)}
    pairs = [(index[c["robots"][0]], index[c["robots"][1]], int(c["step"])) for c in ep.get("collision_pairs", [])]
    return tracks, pairs


def _team_title(k: int, ep: dict, tracks, pairs) -> str:
    arrived = [r for r in ep["robots"] if r["arrived"]]
    times = [r["arrival_time"] for r in arrived]
    arr = (
        f"all {len(tracks)} arrived, makespan {max(times)}"
        if len(arrived) == len(tracks)
        else (f"{len(arrived)} of {len(tracks)} arrived")
    )
    walls = sum(len(c) for _, _, c, _ in tracks)
    return (
        f"Episode {k}\n{arr}; robot-robot collisions {len(pairs)}, robot-obstacle {walls}; "
        f"min distance {ep['min_inter_robot_distance']:.2f}; R = {ep['R']:.2f}"
    )


def episode_gif(log: LogData, k: int, path: str | Path, fps: float = 4.0, dpi: int = 80) -> Path:
    """Episode ``k`` step by step as an animated GIF (one frame per time step).

    A team's episode draws every robot in its own colour (``team_plots.COLOURS``), its
    goal as a star of that colour, a red cross at its obstacle collisions and a black
    cross at both robots of a robot-robot collision; an arrived robot stays where it is.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter

    from pathplan_cli.analysis.plots import FIGSIZE, _episode_title, draw_world

    ep = log.episode(k)  # PathplanError if absent
    tracks, pairs = _tracks(ep)
    fig, ax = plt.subplots(figsize=FIGSIZE)
    draw_world(ax, log.world)
    artists = []
    for i, (name, _, _, c) in enumerate(tracks):
        c = c or "tab:blue"
        if "robots" in ep:
            ax.plot(*log.world.team[i].goal, "*", color=c, ms=11, zorder=5)
        (line,) = ax.plot([], [], "-", color=c, lw=1.5, zorder=3, label=name if "robots" in ep else None)
        (dots,) = ax.plot([], [], ".", color=c, ms=5, zorder=4)
        (robot,) = ax.plot([], [], "o", color=c, ms=9, zorder=6)
        (hits,) = ax.plot([], [], "x", color="red", ms=10, mew=2.5, zorder=7)
        artists.append((line, dots, robot, hits))
    (bumps,) = ax.plot([], [], "x", color="black", ms=10, mew=2.5, zorder=8)
    label = ax.text(
        0.02, 0.97, "", transform=ax.transAxes, va="top", fontsize=9, bbox=dict(fc="white", ec="0.7", alpha=0.8)
    )
    if "robots" in ep:
        ax.set_title(_team_title(k, ep, tracks, pairs), fontsize=9)
        ax.legend(loc="lower right", fontsize=7)
    else:
        ax.set_title(
            _episode_title(
                f"Episode {k}", ep["arrived"], ep["arrival_time"], ep["collision_steps"], ep["min_clearance"], ep["R"]
            ),
            fontsize=10,
        )
    fig.tight_layout()
    n_frames = max(len(p) for _, p, _, _ in tracks)

    def at(p: np.ndarray, t: int) -> np.ndarray:
        return p[min(t, len(p) - 1)]  # an arrived robot stays at its last position

    def frame(t: int):
        hit_now = False
        for (_, p, cs, _), (line, dots, robot, hits) in zip(tracks, artists, strict=True):
            q = p[: t + 1]
            line.set_data(q[:, 0], q[:, 1])
            dots.set_data(q[:, 0], q[:, 1])
            robot.set_data([at(p, t)[0]], [at(p, t)[1]])
            h = [s for s in sorted(cs) if s <= t and s < len(p)]
            hits.set_data(p[h, 0] if h else [], p[h, 1] if h else [])
            hit_now |= t in cs
        xs = [at(tracks[r][1], s) for i, j, s in pairs if s <= t for r in (i, j)]
        bumps.set_data([x[0] for x in xs], [x[1] for x in xs])
        hit_now |= any(s == t for _, _, s in pairs)
        label.set_text(f"t = {t}" + ("  collision" if hit_now else ""))
        return (*(a for group in artists for a in group), bumps, label)

    anim = FuncAnimation(fig, frame, frames=n_frames, blit=False)
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        anim.save(path, writer=PillowWriter(fps=fps), dpi=dpi)
    except OSError as err:
        raise PathplanError(f"{path}: cannot write the GIF ({err.strerror or err})") from None
    finally:
        plt.close(fig)
    return path


CSV_COLUMNS = (
    "index",
    "robot",
    "steps",
    "arrived",
    "arrival_time",
    "n_collisions",
    "min_clearance",
    "R",
    "R_time",
    "R_dist",
    "b1_before",
    "b2_before",
    "b3_before",
    "b1_after",
    "b2_after",
    "b3_after",
    "e1",
    "e2",
    "e3",
)
"""One row per robot per episode (one robot: one row, ``robot`` its name, ``robot`` in a classic world).
``steps`` .. ``R_dist`` are that robot's (``n_collisions`` with obstacles and walls; ``arrival_time``
empty on a timeout); ``b*`` and ``e1..e3`` (eligibility sums ``sum_t e_k(t)``) the episode's, the same
on each of its robots' rows; with per-robot weights the log holds robot 0's row, and the other
robots' rows leave them empty."""


def export_csv(log: LogData, path: str | Path) -> Path:
    """Per-episode scalars, a row per robot per episode, columns :data:`CSV_COLUMNS` (floats as ``repr``)."""
    from pathplan_cli.runlog.robots import robot_table

    names = [r.name for r in log.world.team]
    R, n = len(names), len(log)
    rob = robot_table(log)
    wf = log.experiment.objective.weight_field
    own = np.tile(np.arange(R) == 0, n) if wf is not None and wf.kind == "robot" else np.ones(n * R, bool)

    def episode(a: np.ndarray) -> list:  # the episode's value on each of its robots' rows
        return [v if keep else "" for v, keep in zip(np.repeat(a, R).tolist(), own.tolist(), strict=True)]

    cols = [
        np.repeat(log.index, R).tolist(),
        names * n,
        rob["steps"].ravel().tolist(),
        rob["arrived"].ravel().astype(int).tolist(),
        [("" if a < 0 else a) for a in rob["arrival_time"].ravel().tolist()],
        rob["n_collisions"].ravel().tolist(),
        *(rob[name].ravel().tolist() for name in ("min_clearance", "R", "R_time", "R_dist")),
        *(episode(log.b_before[:, j]) for j in range(3)),
        *(episode(log.b_after[:, j]) for j in range(3)),
        *(episode(log.eligibility[:, j]) for j in range(3)),
    ]
    path = Path(path)
    try:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        with open(path, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(CSV_COLUMNS)
            w.writerows(zip(*cols))
    except OSError as err:
        raise PathplanError(f"{path}: cannot write the CSV ({err.strerror or err})") from None
    return path
