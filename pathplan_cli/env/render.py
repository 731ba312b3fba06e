"""``render_mode="rgb_array"``: the world and the path so far as an ``(H, W, 3)`` uint8 array.

Drawn with matplotlib's Agg canvas directly (no pyplot, so no global figure state).
"""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from pathplan_cli.analysis.drawing import draw_world
from pathplan_cli.config import World

SIZE = 4.0
"""Figure side [inches]; at DPI the frame is 400 x 400 pixels."""
DPI = 100


def frame(world: World, positions: np.ndarray, collisions: list[int]) -> np.ndarray:
    """Walls, obstacles, start, goal, the path ``positions`` (n, 2) and its collisions (red x)."""
    fig = Figure(figsize=(SIZE, SIZE), dpi=DPI)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0.02, 0.02, 0.96, 0.96))
    draw_world(ax, world)
    ax.plot(positions[:, 0], positions[:, 1], ".-", color="tab:blue", lw=1.2, ms=3)
    ax.plot(*positions[-1], "o", color="tab:blue", ms=6)
    if collisions:
        hit = positions[np.array(collisions)]
        ax.plot(hit[:, 0], hit[:, 1], "x", color="red", ms=9, mew=2)
    ax.set_axis_off()
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[:, :, :3].copy()
