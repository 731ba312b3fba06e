"""``pathplan reproduce``: the paper's Sect. 4 for several seeds, its figures and table into docs/ (``make reproduce``)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated

import typer

from pathplan_cli.cli.console import err, out
from pathplan_cli.cli.options import DEFAULT_EXPERIMENT, DEFAULT_WORLD, ExperimentOpt, WorldArg
from pathplan_cli.errors import PathplanError


def reproduce(
    world: WorldArg = DEFAULT_WORLD,
    experiment: ExperimentOpt = DEFAULT_EXPERIMENT,
    seeds: Annotated[
        list[int] | None, typer.Option("--seed", "-s", min=0, help="A seed to run (repeat the flag; default 0, 1, 2).")
    ] = None,
    episodes: Annotated[
        int | None, typer.Option("--episodes", "-n", min=1, help="Episodes per seed (default: the experiment's).")
    ] = None,
    window: Annotated[
        int, typer.Option("--window", min=1, help="Episodes per window of Fig. 3 and the table.")
    ] = 10_000,
    workers: Annotated[
        int | None, typer.Option("--workers", "-j", min=1, help="Runs at a time (default: cores).")
    ] = None,
    out_dir: Annotated[Path, typer.Option("--out", "-o", help="Where the runs go, one seed-<s>/ each.")] = Path(
        "runs/reproduce"
    ),
    docs: Annotated[Path, typer.Option("--docs", help="Folder for the figures and reproduction.md.")] = Path("docs"),
    readme: Annotated[
        Path | None, typer.Option("--readme", help="README whose reproduce markers get the table (none: not written).")
    ] = None,
    force: Annotated[bool, typer.Option("--force", help="Replace the figures and table already in --docs.")] = False,
) -> None:
    """One run of the paper's experiment per seed (resumed if cut short), then Figs. 3-6, the table of
    paper against this project in DOCS/reproduction.md, and the same table in --readme."""
    from pathplan_cli import config
    from pathplan_cli.runs import reproduce as rp

    seeds = sorted(set(seeds or [0, 1, 2]))
    if readme is not None and not readme.is_file():
        raise PathplanError(f"--readme {readme}: no such file")
    if docs.exists() and not docs.is_dir():
        raise PathplanError(f"--docs {docs}: exists and is not a directory")
    taken = [n for n in rp.DOC_FILES if (docs / n).exists()]
    if taken and not force:
        raise PathplanError(
            f"--docs {docs}: holds {', '.join(taken[:3])}{', ...' * (len(taken) > 3)} (pass --force to replace)"
        )
    w, e = config.load_world(world), config.load_experiment(experiment)
    for s in seeds:  # every seed and the episodes checked before any run starts
        config.with_overrides(e, seed=s, episodes=episodes)
    err.print(f"reproducing on {w.name}: seeds {seeds}, runs under {out_dir} ...", highlight=False)
    results = rp.reproduce(w, e, seeds, out_dir, episodes=episodes, window=window, workers=workers)
    command = "pathplan reproduce " + " ".join(f"--seed {s}" for s in seeds)
    used = workers or min(len(seeds), os.cpu_count() or 1)
    text = rp.write_docs(results, window, docs, readme, command, used)
    out.print(text, highlight=False, markup=False, soft_wrap=True)
    ok = all(all(r.criteria().values()) for r in results)
    out.print(
        "the four findings and Fig. 3's shape (a)-(e) met for every seed"
        if ok
        else "some criteria are not met (see the table)",
        highlight=False,
    )
    out.print(f"figures and table in {docs}/", highlight=False)
