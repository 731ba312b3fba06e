"""A world drawn on a matplotlib ``Axes``: walls, obstacles, start and goal.

No pyplot and no backend choice here, so the Gymnasium environment's renderer
and the figures of :mod:`pathplan_cli.analysis.plots` draw the same world.
"""

from __future__ import annotations

from matplotlib import patches

from pathplan_cli.config import World, obstacle_outlines


def draw_world(ax, world: World) -> None:
    """Walls, obstacles, start (green) and goal (red, with its arrival radius) on ``ax``."""
    W, H = float(world.arena.width), float(world.arena.height)
    ax.add_patch(patches.Rectangle((0, 0), W, H, fill=False, lw=2.0, ec="black"))
    style = dict(fc="0.6", ec="0.25", lw=1.0)
    outlines, circles = obstacle_outlines(world)
    for outline in outlines:
        ax.add_patch(patches.Polygon(outline, closed=True, **style))
    for cx, cy, r in circles:
        ax.add_patch(patches.Circle((cx, cy), r, **style))
    if world.robots is None:  # a team's starts and goals are drawn in the robots' colours (team_plots)
        sx, sy = world.start
        gx, gy = world.goal
        if world.goal_radius > 0:
            ax.add_patch(
                patches.Circle((gx, gy), world.goal_radius, fc=(0.85, 0.15, 0.1, 0.15), ec=(0.85, 0.15, 0.1), lw=0.8)
            )
        ax.plot([sx], [sy], "o", color="tab:green", ms=8, zorder=5, label="start")
        ax.plot([gx], [gy], "*", color="tab:red", ms=12, zorder=5, label="goal")
    pad = 0.02 * max(W, H)
    ax.set_xlim(-pad, W + pad)
    ax.set_ylim(-pad, H + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x [world units]")
    ax.set_ylabel("y [world units]")
