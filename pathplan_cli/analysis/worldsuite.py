"""A sample of a generated world suite, easiest to hardest, each with its shortest lattice path."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pathplan_cli import config
from pathplan_cli.analysis.plots import _save, draw_world, plt
from pathplan_cli.errors import PathplanError
from pathplan_cli.worldgen import read_index, shortest_path


def plot_sample(folder: str | Path, png: str | Path, count: int = 12, cols: int = 4) -> Path:
    """``count`` worlds of ``folder`` evenly spread over its difficulty ranks -> PNG."""
    folder = Path(folder)
    rows = sorted(read_index(folder), key=lambda r: r["difficulty_rank"])
    if count < 1:
        raise PathplanError(f"--count must be at least 1, got {count}")
    pick = [rows[int(k)] for k in np.unique(np.linspace(0, len(rows) - 1, min(count, len(rows))).round())]
    nrows = int(np.ceil(len(pick) / cols))
    fig, axes = plt.subplots(nrows, cols, figsize=(3.2 * cols, 3.3 * nrows), squeeze=False)
    for ax in axes.ravel()[len(pick) :]:
        ax.axis("off")
    for ax, r in zip(axes.ravel(), pick):
        world = config.load_world(folder / r["file"])
        draw_world(ax, world)
        path = shortest_path(world)
        if path is not None:
            ax.plot(path.positions[:, 0], path.positions[:, 1], "-", color="tab:blue", lw=1.2)
        ax.set_title(
            f"{world.name}: rank {int(r['difficulty_rank'])}/{len(rows)}\n"
            f"density {r['density']:.2f}, tort. {r['tortuosity']:.2f}, min clr {r['path_min_clearance']:.1f}",
            fontsize=8,
        )
        ax.set_xlabel("")
        ax.set_ylabel("")
        ax.tick_params(labelsize=6)
    fig.suptitle(
        f"{folder.name}: {len(pick)} of {len(rows)} worlds, easiest to hardest (shortest lattice path in blue)"
    )
    fig.tight_layout()
    return _save(fig, Path(png))
