"""Figures from a run's log (the paper's Figs. 3-6), drawn with matplotlib's Agg backend.

* Fig. 3: ``R``, ``R_time``, ``R_dist`` averaged over each window of episodes
  (10,000 in the paper); several runs (seeds) give a mean +- sd band;
* Fig. 4: the weights ``b1``, ``b2``, ``b3`` (and a team's ``b_rep``, ``b_att``) over learning;
* Figs. 5-6: the deterministic path (``T -> 0``, argmin) with the initial and the
  learned weights, re-planned from the logged world and experiment;
* a weight-field run (Sect. 4.3) adds Fig. 7, each ``b_k(x, y)`` as a heat map
  over the world with the learned and the unlearned deterministic paths, and
  Fig. 8, the weights of the cells the learned path visits most over learning
  (from the log's ``/field`` channel).

Everything needed is in the log (:func:`pathplan_cli.runlog.read_log`); nothing is
printed. :func:`draw_world` and :func:`plot_episode` also serve ``pathplan plan --plot``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # no display, ever: figures go to files

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pathplan_cli.analysis.drawing import draw_world  # noqa: E402
from pathplan_cli.analysis.stats import window_means  # noqa: E402
from pathplan_cli.config import World  # noqa: E402
from pathplan_cli.errors import PathplanError  # noqa: E402
from pathplan_cli.runlog import LogData, read_log  # noqa: E402
from pathplan_cli.runlog.field import FIELD_EVERY, FieldHistory  # noqa: E402

FIGSIZE = (8.0, 5.0)
"""Figure size [inches]; at DPI this gives 800 x 500 pixel PNGs."""
DPI = 100
TERM_LABELS = ("b1 (E_goal)", "b2 (E_smth)", "b3 (E_clsn)")
FIGURES = (
    "fig3_reward.png",
    "fig4_weights.png",
    "fig5_path_initial.png",
    "fig6_path_learned.png",
    "fig7_weight_field.png",
    "fig8_field_cells.png",
)
"""Every figure :func:`plot_run` may write into a run directory."""


def _save(fig, path: Path) -> Path:
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=DPI)
    except OSError as err:
        raise PathplanError(f"{path}: cannot write the figure ({err.strerror or err})") from None
    finally:
        plt.close(fig)
    return path


def effective_window(n: int, window: int) -> int:
    """``window`` [episodes], reduced to ``n // 10`` (at least 1) for a run shorter than 10 windows."""
    if window < 1:
        raise PathplanError(f"window must be at least 1 episode, got {window}")
    return max(1, min(int(window), n // 10))


def _draw_path(ax, positions: np.ndarray, collision_steps: Sequence[int]) -> None:
    """The path ``r_0..r_N``; a collision at time ``t`` (segment ``r_{t-1} -> r_t``) is drawn red
    and marked with an x at ``r_t``. Time labels: :func:`_label_steps`, once the layout is final."""
    p = np.asarray(positions, dtype=float).reshape(-1, 2)
    n = len(p) - 1
    ax.plot(p[:, 0], p[:, 1], "-", color="tab:blue", lw=1.5, zorder=3, label="path")
    ax.plot(p[:, 0], p[:, 1], ".", color="tab:blue", ms=5, zorder=4)
    cs = [t for t in collision_steps if 1 <= t <= n]
    for j, t in enumerate(cs):
        ax.plot(p[t - 1 : t + 1, 0], p[t - 1 : t + 1, 1], "-", color="red", lw=2.5, zorder=4)
        ax.plot([p[t, 0]], [p[t, 1]], "x", color="red", ms=10, mew=2.5, zorder=7, label="collision" if j == 0 else None)


LABEL_GAP = 6.0
"""Points between a time label and the path, to the left of the direction of travel."""


def _label_steps(ax, positions: np.ndarray, collision_steps: Sequence[int]) -> int:
    """Time labels on the path, none overlapping another: first the collisions (red ``t=15``), the start
    and the end, then every other step in order, each left out where it would overlap one already drawn.
    One label per run of equal positions (``0-120`` for a robot that never moved). Returns the labels drawn."""
    p = np.asarray(positions, dtype=float).reshape(-1, 2)
    n = len(p) - 1
    runs = []  # (t, u): the robot stands at p[t] from step t to step u
    t = 0
    while t <= n:
        u = t
        while u < n and np.array_equal(p[u + 1], p[t]):
            u += 1
        runs.append((t, u))
        t = u + 1
    hits = {t for t in collision_steps if 1 <= t <= n}
    first = [r for r in runs if hits & set(range(r[0], r[1] + 1))] + [runs[0], runs[-1]]
    renderer = ax.figure.canvas.get_renderer()
    xy = ax.transData.transform(p)
    placed: list = []
    for t, u in dict.fromkeys(first + runs):  # in priority order, each once
        hit = min(hits & set(range(t, u + 1)), default=None)
        text = f"t={hit}" if hit is not None else str(t) if u == t else f"{t}-{u}"
        d = xy[min(u + 1, n)] - xy[max(t - 1, 0)]
        side = np.array([-d[1], d[0]]) / np.hypot(*d) if np.any(d) else np.array([0.7, 0.7])
        dx, dy = LABEL_GAP * side
        ann = ax.annotate(
            text,
            p[t],
            textcoords="offset points",
            xytext=(dx, dy),
            ha="left" if dx > 0.3 * LABEL_GAP else "right" if dx < -0.3 * LABEL_GAP else "center",
            va="bottom" if dy > 0.3 * LABEL_GAP else "top" if dy < -0.3 * LABEL_GAP else "center",
            fontsize=8 if hit is not None else 7,
            color="red" if hit is not None else "0.2",
            zorder=7 if hit is not None else 6,
        )
        box = ann.get_window_extent(renderer).expanded(1.15, 1.2)
        if any(box.overlaps(b) for b in placed):
            ann.remove()
            continue
        placed.append(box)
    return len(placed)


def _episode_title(
    title: str, arrived: bool, arrival_time: int | None, collisions: Sequence[int], min_clearance: float, R: float
) -> str:
    arr = f"arrived at t={arrival_time}" if arrived else "timeout"
    col = f"collisions at t={', '.join(map(str, collisions))}" if collisions else "no collision"
    return f"{title}\n{arr}; {col}; min clearance {min_clearance:.2f}; R = {R:.2f}"


def plot_episode(world: World, episode, path_png: str | Path, title: str = "") -> Path:
    """One ``episode.Episode`` drawn on its world (time steps labelled, collisions marked) -> PNG."""
    fig, ax = plt.subplots(figsize=FIGSIZE)
    draw_world(ax, world)
    _draw_path(ax, episode.positions, episode.collision_steps)
    ax.set_title(
        _episode_title(
            title, episode.arrived, episode.arrival_time, episode.collision_steps, episode.min_clearance, episode.R
        ),
        fontsize=10,
    )
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    _label_steps(ax, episode.positions, episode.collision_steps)  # where the layout has put the axes
    return _save(fig, Path(path_png))


# ----------------------------------------------------------------------- curves
def _need_episodes(log: LogData) -> None:
    if len(log) == 0:
        raise PathplanError(f"{log.run_dir}: the log holds no episodes to plot")


def plot_rewards(
    logs: Sequence[LogData],
    path_png: str | Path,
    window: int = 10_000,
    *,
    episodes: int | None = None,
    marks: Sequence[tuple[float, float, str]] = (),
) -> Path:
    """Fig. 3: window means of ``R``, ``R_time``, ``R_dist`` against episodes; with several
    runs, the mean over runs and a +- 1 sd band (runs truncated to the shortest).

    ``episodes``: draw only the first that many; ``marks``: reference points
    ``(episode, R, label)`` (e.g. the paper's values), drawn as open symbols."""
    if not logs:
        raise PathplanError("plot_rewards: no runs given")
    for log in logs:
        _need_episodes(log)
    n = min(len(log) for log in logs)
    if episodes is not None:
        n = min(n, episodes)
    w = effective_window(n, window)
    fig, ax = plt.subplots(figsize=FIGSIZE)
    first = int(logs[0].index[0])
    for name, color in (("R", "black"), ("R_time", "tab:blue"), ("R_dist", "tab:orange")):
        curves = []
        for log in logs:
            x, m = window_means(getattr(log, name)[:n], w)
            curves.append(m)
        M = np.vstack(curves)
        x = x + first
        mean = M.mean(axis=0)
        ax.plot(
            x, mean, "-", color=color, lw=2 if name == "R" else 1.3, marker="." if len(x) < 40 else None, label=name
        )
        if len(logs) > 1:
            sd = M.std(axis=0, ddof=1)
            ax.fill_between(x, mean - sd, mean + sd, color=color, alpha=0.2, lw=0)
    for (mx, my, label), sym in zip(marks, "osD^v", strict=False):
        ax.plot([mx], [my], sym, mfc="none", mec="crimson", ms=8, mew=1.5, label=label)
    runs = f"{len(logs)} runs, mean ± sd" if len(logs) > 1 else logs[0].world.name
    span = f", first {n:,} episodes" if episodes is not None else ""
    ax.set_title(f"Reward, mean over each window of {w:,} episodes ({runs}{span})", fontsize=10)
    ax.set_xlabel("episode")
    ax.set_ylabel("reward [0-10]")
    ax.set_ylim(-0.3, 10.3)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    return _save(fig, Path(path_png))


INTERACTION_LABELS = {"rep": ("b_rep (E_rep)", "tab:purple"), "att": ("b_att (E_att)", "tab:orange")}


def weight_columns(log: LogData) -> list[tuple[str, str, np.ndarray, np.ndarray]]:
    """Every weight the run learns, as ``(label, colour, before (n,), after (n,))``: b1..b3, then a
    team's interaction weights (``b_rep``, ``b_att``) present in its experiment."""
    cols = [
        (label, color, log.b_before[:, k], log.b_after[:, k])
        for k, (label, color) in enumerate(zip(TERM_LABELS, ("tab:blue", "tab:green", "tab:red"), strict=True))
    ]
    for name, _ in log.experiment.objective.interaction_terms():
        k = ("rep", "att").index(name)
        cols.append((*INTERACTION_LABELS[name], log.interaction_b_before[:, k], log.interaction_b_after[:, k]))
    return cols


def weights_figure(logs: LogData | Sequence[LogData], max_points: int = 2000):
    """Fig. 4 as a matplotlib Figure: every weight after each episode (thinned to ``max_points``),
    each named in the legend. Several logs (one per seed) are drawn in the same colours, the first
    solid. Per-robot weights: the log holds robot 0's row, and the title says so."""
    logs = [logs] if isinstance(logs, LogData) else list(logs)
    for log in logs:
        _need_episodes(log)
    fig, ax = plt.subplots(figsize=FIGSIZE)
    below = False
    for j, log in enumerate(logs):
        step = max(1, int(np.ceil(len(log) / max_points)))
        sel = np.r_[np.arange(0, len(log), step), len(log) - 1]
        x = np.r_[log.index[0], log.index[sel] + 1]  # b after episode k = b before episode k+1
        for label, color, before, after in weight_columns(log):
            y = np.r_[before[0], after[sel]]
            below |= bool((after < 0).any())
            ax.plot(
                x,
                y,
                "-",
                color=color,
                lw=1.5 if j == 0 else 0.8,
                alpha=1.0 if j == 0 else 0.5,
                label=label if j == 0 else None,
            )
    if below:
        ax.axhline(0.0, color="0.5", lw=0.8, ls=":")  # b3 < 0 makes E_clsn attract (Eq. 5)
    seeds = f", {len(logs)} runs (first solid)" if len(logs) > 1 else ""
    wf = logs[0].experiment.objective.weight_field
    who = (
        f", robot 0 ({logs[0].world.team[0].name})'s row of the per-robot weights" if wf and wf.kind == "robot" else ""
    )
    title = f"Weights over learning ({logs[0].world.name}, {len(logs[0]):,} episodes{seeds}{who})"
    ax.set_title(title, fontsize=10)
    ax.set_xlabel("episode")
    ax.set_ylabel("weight")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    return fig


def plot_weights(logs: LogData | Sequence[LogData], path_png: str | Path, max_points: int = 2000) -> Path:
    """Fig. 4 (:func:`weights_figure`) -> PNG."""
    return _save(weights_figure(logs, max_points), Path(path_png))


def deterministic_path(log: LogData, weights: Sequence[float]):
    """The argmin path (``uniforms=None``) of the logged world with ``weights`` -> ``episode.Episode``."""
    from pathplan_cli.core.objective import Scene
    from pathplan_cli.core.team import rollout

    scene = Scene.build(log.world, log.experiment)
    e = log.experiment
    return rollout(scene, np.asarray(weights, dtype=float), e.policy.temperature, e.reward, uniforms=None)


def figure_names(world: World, experiment) -> tuple[str, ...]:
    """The figures :func:`plot_run` writes for a run of ``world`` and ``experiment``: Figs. 3-6,
    and Figs. 7-8 for a one-robot weight-field run."""
    from pathplan_cli.core.team import is_team

    field = experiment.objective.weight_field is not None and not is_team(world, experiment)
    return FIGURES if field else FIGURES[:4]


def plot_run(run_dir: str | Path, window: int = 10_000, log: LogData | None = None) -> list[Path]:
    """Figs. 3-6 of one run from its log alone -> the PNGs written into ``run_dir``
    (``log``: the run's log if the caller has read it already, e.g. to report its notes)."""
    run_dir = Path(run_dir)
    log = read_log(run_dir) if log is None else log
    _need_episodes(log)
    out_dir = run_dir if run_dir.is_dir() else run_dir.parent
    out = [plot_rewards([log], out_dir / "fig3_reward.png", window)]
    if np.isnan(log.b_after).all():  # a baseline's log (ORCA): no weights, so no Figs. 4-6
        return out
    out.append(plot_weights(log, out_dir / "fig4_weights.png"))
    from pathplan_cli.core.team import is_team

    if is_team(log.world, log.experiment):  # several robots: every robot's path, one colour each
        from pathplan_cli.analysis.team_plots import plot_team_paths

        return out + plot_team_paths(log, out_dir)
    b0 = np.array(log.experiment.objective.weights, dtype=float)
    hist = None
    if log.experiment.objective.weight_field is not None:
        from pathplan_cli.runlog.field import read_fields

        hist = read_fields(run_dir)
    if hist is None:
        out += plot_paths(log, out_dir, b0, log.b_after[-1])
        return out
    out += plot_paths(log, out_dir, b0, hist.b[-1])  # the learned field, every cell's
    out += [plot_field(log, hist, out_dir / "fig7_weight_field.png")]
    out += [plot_field_cells(log, hist, out_dir / "fig8_field_cells.png")]
    return out


def plot_paths(
    log: LogData, out_dir: str | Path, initial: Sequence[float], learned: Sequence[float], note: str = ""
) -> list[Path]:
    """Figs. 5-6: the deterministic path with the ``initial`` and the ``learned`` weights
    -> ``fig5_path_initial.png``, ``fig6_path_learned.png`` in ``out_dir``."""
    out = []
    for name, b, what in (("fig5_path_initial.png", initial, "initial"), ("fig6_path_learned.png", learned, "learned")):
        if np.ndim(b) == 2:  # a weight field
            title = f"Deterministic path with the {what} weight field ({len(b)} cells)"
        else:
            bs = ", ".join(f"{v:.4g}" for v in b)
            title = f"Deterministic path with the {what} weights b = ({bs})"
        if what == "learned":
            title += f" after {len(log):,} episodes"
        if note:
            title += f", {note}"
        out.append(plot_episode(log.world, deterministic_path(log, b), Path(out_dir) / name, title))
    return out


# ------------------------------------------------------------------ weight field
def plot_field(log: LogData, hist: FieldHistory, path_png: str | Path, title: str = "") -> Path:
    """Fig. 7: the learned field ``b_k(x, y)``, one panel per term, with the deterministic paths."""
    nx, ny = hist.cells
    W, H = hist.width, hist.height
    grid = hist.grid(-1)  # [ix][iy][k]
    b0 = np.asarray(log.experiment.objective.weights, dtype=float)
    learned = deterministic_path(log, hist.b[-1])
    initial = deterministic_path(log, b0)
    fig, axes = plt.subplots(1, 3, figsize=(15.0, 5.2))
    for k, ax in enumerate(axes):
        rel = grid[:, :, k].T - b0[k]  # rows = y for imshow
        lim = max(float(np.abs(rel).max()), 1e-9)
        im = ax.imshow(
            grid[:, :, k].T,
            origin="lower",
            extent=(0, W, 0, H),
            cmap="coolwarm",
            vmin=b0[k] - lim,
            vmax=b0[k] + lim,
            alpha=0.85,
            interpolation="nearest",
        )
        draw_world(ax, log.world)
        ax.plot(*initial.positions.T, "--", color="0.3", lw=1.0, label="initial b")
        ax.plot(*learned.positions.T, "-o", color="black", ms=2.5, lw=1.4, label="learned field")
        for x in np.arange(1, nx) * W / nx:
            ax.axvline(x, color="0.5", lw=0.4)
        for y in np.arange(1, ny) * H / ny:
            ax.axhline(y, color="0.5", lw=0.4)
        ax.set_xlim(0, W)
        ax.set_ylim(0, H)
        ax.set_aspect("equal")
        ax.set_title(f"{TERM_LABELS[k]}, start {b0[k]:g}", fontsize=10)
        fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04)
        if k == 0:
            ax.legend(loc="lower right", fontsize=7)
    head = f"{log.world.name}: learned weight field {nx} x {ny} after {int(hist.episodes[-1]):,} episodes"
    fig.suptitle(head + (f" ({title})" if title else ""), fontsize=11)
    fig.tight_layout()
    return _save(fig, Path(path_png))


def visited_cells(log: LogData, hist: FieldHistory, n: int = 4) -> list[int]:
    """The ``n`` cells with the most steps of the learned deterministic path."""
    from pathplan_cli.core.objective import Scene

    scene = Scene.build(log.world, log.experiment)
    ep = deterministic_path(log, hist.b[-1])
    counts = np.bincount(ep.cells, minlength=scene.n_cells)
    return [int(c) for c in np.argsort(-counts, kind="stable")[:n] if counts[c] > 0]


def plot_field_cells(log: LogData, hist: FieldHistory, path_png: str | Path, n: int = 4) -> Path:
    """Fig. 8: ``b1, b2, b3`` of the ``n`` most visited cells at every ``/field`` message."""
    cells = visited_cells(log, hist, n)
    nx, ny = hist.cells
    b0 = np.asarray(log.experiment.objective.weights, dtype=float)
    x = np.r_[0, hist.episodes]
    fig, axes = plt.subplots(1, 3, figsize=(15.0, 4.5), sharex=True)
    marker = "o" if len(x) <= 60 else None  # the samples themselves, where they are few enough to see
    for k, ax in enumerate(axes):
        for c in cells:
            ix, iy = divmod(c, ny)
            ax.plot(x, np.r_[b0[k], hist.b[:, c, k]], "-", lw=1.2, marker=marker, ms=3.5, label=f"cell ({ix}, {iy})")
        ax.set_title(TERM_LABELS[k], fontsize=10)
        ax.set_xlabel("episode")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("weight")
    axes[0].legend(loc="best", fontsize=8)
    fig.suptitle(
        f"{log.world.name}: weights of the {len(cells)} cells the learned path visits most ({nx} x {ny} field)\n"
        f"sampled every {FIELD_EVERY:,} episodes and at the end of each session (dots); lines join the samples",
        fontsize=11,
    )
    fig.tight_layout()
    return _save(fig, Path(path_png))
