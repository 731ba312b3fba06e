"""``render_mode="rgb_array"``: the world and the paths so far as an ``(H, W, 3)`` uint8 array.

Drawn with matplotlib's Agg canvas directly (no pyplot figure, so no global figure state).
"""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from pathplan_cli.analysis.drawing import draw_world
from pathplan_cli.analysis.team_plots import draw_team
from pathplan_cli.config import World
from pathplan_cli.core.team_walk import TeamWalk

SIZE = 4.0
"""Figure side [inches]; at DPI the frame is 400 x 400 pixels."""
DPI = 100


def frame(world: World, tw: TeamWalk) -> np.ndarray:
    """Walls, obstacles, starts, goals and every robot's path so far, its collisions with
    obstacles (red x) and with robots (black x); a world without ``robots:`` in the one-robot style."""
    fig = Figure(figsize=(SIZE, SIZE), dpi=DPI)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0.02, 0.02, 0.96, 0.96))
    paths = [np.array(w.positions) for w in tw.walks]
    if world.robots is None:
        draw_world(ax, world)
        ax.plot(paths[0][:, 0], paths[0][:, 1], ".-", color="tab:blue", lw=1.2, ms=3)
        ax.plot(*paths[0][-1], "o", color="tab:blue", ms=6)
    else:
        draw_team(ax, world, paths, tw.pair_collisions)
    for path, w in zip(paths, tw.walks, strict=True):
        if w.collisions:
            hit = path[np.array(w.collisions)]
            ax.plot(hit[:, 0], hit[:, 1], "x", color="red", ms=9, mew=2)
    ax.set_axis_off()
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[:, :, :3].copy()
