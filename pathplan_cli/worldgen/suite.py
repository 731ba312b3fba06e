"""A batch of generated worlds on disk: ``<prefix>-000.yaml`` ... and ``index.csv``.

The prefix is the output folder's name (``worlds/suite`` -> ``suite-000.yaml``), so the
same command writes the same bytes.
"""

from __future__ import annotations

import csv
from collections.abc import Callable
from pathlib import Path

from pathplan_cli.config.limits import MAX_SEED
from pathplan_cli.errors import PathplanError
from pathplan_cli.worldgen.generate import Generated, Params, generate
from pathplan_cli.worldgen.metrics import describe, metrics, rank

MAX_WORLDS = 10_000
SUMMARY = (
    "obstacles",
    "density",
    "dispersion",
    "free_clearance_mean",
    "path_length",
    "path_steps",
    "straight_distance",
    "tortuosity",
    "path_min_clearance",
    "path_mean_clearance",
    "max_steps",
)
"""The difficulty metrics a batch is summarised by (``index.csv`` columns after its identifiers)."""
COLUMNS = ["file", "seed", "index", "difficulty_rank", "density_target", *SUMMARY]


def prepare(out: Path, force: bool) -> None:
    """Refuse an existing non-empty ``out`` unless ``force``; with it, remove the previous batch."""
    if out.exists() and not out.is_dir():
        raise PathplanError(f"{out}: exists and is not a directory")
    if out.is_dir() and any(out.iterdir()):
        if not force:
            raise PathplanError(f"{out}: exists and is not empty; pass --force to replace its generated worlds")
        for f in [*out.glob(f"{out.name}-[0-9]*.yaml"), out / "index.csv"]:
            f.unlink(missing_ok=True)
    out.mkdir(parents=True, exist_ok=True)


def write(
    out: Path, n: int, seed: int, params: Params, force: bool = False, progress: Callable[[int], None] | None = None
) -> list[dict]:
    """Generate ``n`` worlds into ``out`` and index them; the rows of ``index.csv``."""
    check_batch(n, seed)
    params.check()
    prepare(out, force)
    rows = []
    for i in range(n):
        g = generate(seed, i, params, f"{out.name}-{i:03d}", describe=lambda w, p: describe(metrics(w, p)))
        (out / f"{g.name}.yaml").write_text(g.text, encoding="utf-8")
        rows.append(_row(g, seed, i))
        if progress:
            progress(i + 1)
    save_index(out, rows, COLUMNS, rank(rows))
    return rows


def check_batch(n: int, seed: int) -> None:
    """``--n`` and ``--seed`` of a batch."""
    if not 1 <= n <= MAX_WORLDS:
        raise PathplanError(f"--n must lie in [1, {MAX_WORLDS}], got {n}")
    if not 0 <= seed <= MAX_SEED:
        raise PathplanError(f"--seed must lie in [0, {MAX_SEED}] (it seeds NumPy's generator), got {seed}")


def save_index(out: Path, rows: list[dict], columns: list[str], ranks: list[int]) -> None:
    """``out/index.csv``: one row per world, its ``difficulty_rank`` filled in from ``ranks``."""
    for r, k in zip(rows, ranks):
        r["difficulty_rank"] = k
    with (out / "index.csv").open("w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=columns, lineterminator="\n")
        w.writeheader()
        w.writerows({k: _fmt(v) for k, v in r.items()} for r in rows)


def read_index(folder: Path) -> list[dict]:
    """The rows of ``folder/index.csv``, numbers parsed (all but ``file`` and a team's ``family``)."""
    path = folder / "index.csv"
    if not path.is_file():
        raise PathplanError(f"{path}: no such file (is {folder} a folder made by `pathplan worlds generate`?)")
    with path.open(encoding="utf-8") as f:
        return [{k: v if k in ("file", "family") else float(v) for k, v in r.items()} for r in csv.DictReader(f)]


def _row(g: Generated, seed: int, i: int) -> dict:
    return {
        "file": f"{g.name}.yaml",
        "seed": seed,
        "index": i,
        "difficulty_rank": 0,
        "density_target": g.density_target,
        "obstacles": len(g.world.obstacles),
        **metrics(g.world, g.path),
        "max_steps": g.world.max_steps,
    }


def _fmt(v) -> str:
    return f"{v:.4f}" if isinstance(v, float) else str(v)
