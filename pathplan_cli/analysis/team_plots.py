"""A team's paths on its world, one colour per robot (``docs/multi-robot.md``)."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import patches  # noqa: E402

from pathplan_cli.analysis.drawing import draw_world  # noqa: E402
from pathplan_cli.config import World  # noqa: E402
from pathplan_cli.errors import PathplanError  # noqa: E402

COLOURS = plt.get_cmap("tab10").colors
"""Robot ``i`` is drawn in ``COLOURS[i % 10]``."""


def draw_team(ax, world: World, paths: Sequence[np.ndarray], pair_collisions=(), names: Sequence[str] = ()) -> None:
    """The world, every robot's start (circle of its radius), goal disc and path (R of them, ``(N_i + 1, 2)``),
    and a black cross at both robots' positions at every robot-robot collision ``(i, j, t)``."""
    draw_world(ax, world)
    for i, (robot, path) in enumerate(zip(world.team, paths, strict=True)):
        c = COLOURS[i % len(COLOURS)]
        name = names[i] if i < len(names) else robot.name
        if robot.goal_radius > 0:
            ax.add_patch(patches.Circle(robot.goal, robot.goal_radius, fc=(*c, 0.15), ec=c, lw=0.8))
        ax.plot(*robot.goal, "*", color=c, ms=11, zorder=5)
        ax.plot(path[:, 0], path[:, 1], "-o", color=c, ms=2.5, lw=1.2, label=name, zorder=4)
        if robot.robot_radius > 0:
            ax.add_patch(patches.Circle(path[0], robot.robot_radius, fc=(*c, 0.35), ec=c, lw=0.8, zorder=5))
    for i, j, t in pair_collisions:
        for k in (i, j):
            p = paths[k][min(t, len(paths[k]) - 1)]
            ax.plot(p[0], p[1], "x", color="black", ms=8, mew=2, zorder=6)


def plot_team_episode(world: World, episode, path_png: str | Path, title: str = "") -> Path:
    """One :class:`~pathplan_cli.core.team.TeamEpisode` drawn on its world -> PNG."""
    fig, ax = plt.subplots(figsize=(6.4, 6.4 * world.arena.height / world.arena.width + 0.8))
    draw_team(ax, world, [r.positions for r in episode.robots], episode.pair_collisions, episode.names)
    arrived = ", ".join(
        f"{n}: {'t=' + str(r.arrival_time) if r.arrived else 'no'}"
        for n, r in zip(episode.names, episode.robots, strict=True)
    )
    hits = len(episode.pair_collisions)
    walls = sum(len(r.collision_steps) for r in episode.robots)
    sub = f"arrived {arrived}; robot-robot collisions {hits}, robot-obstacle {walls}; R = {episode.R:.2f}"
    ax.set_title(f"{title}\n{sub}" if title else sub, fontsize=8)
    ax.legend(loc="best", fontsize=7)
    fig.tight_layout()
    path_png = Path(path_png)
    fig.savefig(path_png, dpi=110)
    plt.close(fig)
    return path_png


def plot_team_paths(log, out_dir: str | Path) -> list[Path]:
    """Figs. 5-6 of a team run: the deterministic team paths at the initial and the learned weights
    (per-robot weights: every robot's row, from the run's ``weights.json``; the log holds robot 0's)."""
    from pathplan_cli.core.team import TeamScene, team_rollout

    e = log.experiment
    team = TeamScene.build(log.world, e)
    learned = np.array(log.final_weights(), dtype=float)
    if team.per_robot:
        path = Path(out_dir) / "weights.json"
        try:
            learned = np.array(json.loads(path.read_text())["field"]["final"], dtype=float)
        except (OSError, ValueError, KeyError) as err:
            raise PathplanError(f"{path}: per-robot weights are drawn from it, unreadable ({err})") from None
    out = []
    for name, tag, b in (
        ("fig5_path_initial.png", "initial", np.array(e.objective.initial_weights())),
        ("fig6_path_learned.png", "learned", learned),
    ):
        with np.errstate(all="ignore"):
            ep = team_rollout(team, b, e.policy.temperature, e.reward)
        shown = "; ".join("(" + ", ".join(f"{x:.3g}" for x in row) + ")" for row in np.atleast_2d(b))
        title = f"{log.world.name}: deterministic, {tag} b = {shown}"
        out.append(plot_team_episode(log.world, ep, Path(out_dir) / name, title))
    return out
