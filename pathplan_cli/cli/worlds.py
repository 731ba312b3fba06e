"""``pathplan worlds``: the bundled worlds, and generated suites of random worlds."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from functools import partial
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from pathplan_cli import config
from pathplan_cli.cli import render
from pathplan_cli.cli.console import err, out
from pathplan_cli.cli.outputs import ForceOpt, target
from pathplan_cli.errors import PathplanError
from pathplan_cli.worldgen.suite import SUMMARY


def list_worlds() -> None:
    """List the bundled worlds and experiments."""
    ws = [(name, config.load_world(p)) for name, p in config.bundled("worlds").items()]
    es = [(name, config.load_experiment(p)) for name, p in config.bundled("experiments").items()]
    for table in render.worlds_tables(ws, es):
        out.print(table)


def _numbers(text: str, flag: str, count: tuple[int, ...]) -> list[float]:
    try:
        vals = [float(t) for t in text.split(",")]
    except ValueError:
        vals = []
    if len(vals) not in count:
        raise PathplanError(
            f"{flag}: expected {' or '.join(str(c) for c in count)} comma-separated numbers, got {text!r}"
        )
    return vals


def generate(
    n: Annotated[int, typer.Option("--n", help="How many worlds.")],
    seed: Annotated[int, typer.Option("--seed", help="Seed of the batch; world i is drawn from (seed, i).")],
    out_dir: Annotated[Path, typer.Option("--out", help="Folder to write; its name prefixes the files.")],
    density: Annotated[
        str | None,
        typer.Option(
            "--density",
            help="Covered fraction D, or a range LO,HI drawn per world (in [0, 0.5]); default 0.05,0.35 "
            "(teams: 0.03,0.15).",
        ),
    ] = None,
    size: Annotated[
        str | None, typer.Option("--size", help="Arena W,H [world units]; default 150,150 (teams: 80,80).")
    ] = None,
    v_max: Annotated[
        float | None, typer.Option("--v-max", help="Largest candidate speed [units/step]; default 10 (teams: 3).")
    ] = None,
    robots: Annotated[
        str | None,
        typer.Option("--robots", help="Team worlds of R robots, or LO,HI taken in turn (2 to 16); default one robot."),
    ] = None,
    family: Annotated[
        str | None,
        typer.Option("--family", help="With --robots: swap, crossing, circle or corridor; default the four in turn."),
    ] = None,
    force: Annotated[bool, typer.Option("--force", help="Replace the generated worlds of a non-empty --out.")] = False,
) -> None:
    """Generate random solvable worlds (BARN-style clutter) with their difficulty metrics in index.csv."""
    from pathplan_cli.worldgen import Params, teams, write

    if family is not None and robots is None:
        raise PathplanError("--family: give --robots too (the families are of team worlds)")
    base = Params() if robots is None else teams.TEAM
    d = _numbers(density, "--density", (1, 2)) if density is not None else base.density
    w, h = _numbers(size, "--size", (2,)) if size is not None else (base.width, base.height)
    if w != int(w) or h != int(h):
        raise PathplanError(f"--size: expected whole numbers, got {size!r}")
    params = replace(
        base, width=int(w), height=int(h), density=(d[0], d[-1]), v_max=base.v_max if v_max is None else v_max
    )
    if robots is None:
        make = partial(write, out_dir, n, seed, params, force)
    else:
        r = _numbers(robots, "--robots", (1, 2))
        if any(x != int(x) for x in r):
            raise PathplanError(f"--robots: expected whole numbers, got {robots!r}")
        make = partial(teams.write, out_dir, n, seed, params, teams.Team((int(r[0]), int(r[-1])), family), force)
    if err.is_terminal:
        with err.status(f"generating {n} worlds") as status:
            rows = make(progress=lambda i: status.update(f"generated {i}/{n} worlds"))
    else:  # a log or a pipe: a line per world, as a spinner draws nothing there
        rows = make(progress=lambda i: err.print(f"generated {i}/{n} worlds"))
    keys = SUMMARY if robots is None else ("robots", *SUMMARY, *teams.TEAM_SUMMARY)
    out.print(_suite_table(f"{n} worlds in {out_dir}", rows, keys))


def _suite_table(title: str, rows: list[dict], keys: tuple[str, ...] = SUMMARY) -> Table:
    """Min, median and max of each metric over the batch."""
    import numpy as np

    t = Table(title=title)
    for col in ("metric", "min", "median", "max"):
        t.add_column(col, justify="left" if col == "metric" else "right")
    for key in keys:
        v = np.array([r[key] for r in rows], dtype=float)
        t.add_row(key, *(f"{x:.3g}" for x in (v.min(), np.median(v), v.max())))
    return t


def figure(
    folder: Annotated[Path, typer.Argument(help="A folder made by `pathplan worlds generate`.")],
    png: Annotated[Path, typer.Option("--out", help="PNG to write.")] = Path("world-suite.png"),
    count: Annotated[int, typer.Option("--count", help="How many worlds to draw.")] = 12,
    force: ForceOpt = False,
) -> None:
    """Draw a sample of a generated suite, sorted by difficulty, with each shortest lattice path."""
    from pathplan_cli.analysis.worldsuite import plot_sample
    from pathplan_cli.runs.outputs import write_via_tmp

    png = target(png, "--out", ".png", force)
    write_via_tmp(png, lambda tmp: plot_sample(folder, tmp, count))
    out.print(f"wrote {png}")


def group(wrap: Callable[[Callable], Callable]) -> typer.Typer:
    """The ``worlds`` command group; ``wrap`` turns library errors into exit code 2."""
    app = typer.Typer(help="The bundled worlds (no subcommand), or generate a suite of random ones.")

    @app.callback(invoke_without_command=True)
    def _default(ctx: typer.Context) -> None:
        """The bundled worlds and experiments (without a subcommand), or a generated suite."""
        if ctx.invoked_subcommand is None:
            list_worlds()

    app.command("list")(wrap(list_worlds))
    app.command("generate")(wrap(generate))
    app.command("figure")(wrap(figure))
    return app
