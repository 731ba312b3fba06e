"""``pathplan report``: the studies of docs/ from finished sweeps (suite, weight-field, team) and tunes."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Annotated

import typer

from pathplan_cli.cli.console import err, out
from pathplan_cli.cli.outputs import ForceOpt
from pathplan_cli.errors import PathplanError

DocsOpt = Annotated[Path, typer.Option("--docs", help="Folder the figures and tables go to.")]
EvalOpt = Annotated[
    int, typer.Option("--eval", min=1, max=1_000_000, help="Stochastic episodes per run and weights scored.")
]


def _sweep_dir(path: Path) -> Path:
    if not (path / "summary.csv").is_file():
        raise PathplanError(f"{path}: not the output of `pathplan sweep` (no summary.csv in it)")
    return path


def _targets(paths: list[Path], flag: str, force: bool) -> None:
    """Every file a report writes, checked before any work (an existing one needs --force)."""
    from pathplan_cli.runs.outputs import check_output

    for p in paths:
        check_output(p, flag, p.suffix, force)


def _check_doc(doc: Path, marker: str, force: bool) -> None:
    """A ``--doc`` to rewrite between its ``marker`` markers: a file that has them, and ``--force``."""
    from pathplan_cli.analysis import report as rp

    if not doc.is_file():
        raise PathplanError(f"--doc {doc}: no such file")
    if not rp.replace_block(doc.read_text(), marker, "")[1]:
        raise PathplanError(f"--doc {doc}: no <!-- {marker}:begin --> ... <!-- {marker}:end --> markers")
    if not force:
        raise PathplanError(f"--doc {doc}: would be rewritten between its markers (pass --force)")


def _write(path: Path, text: str) -> None:
    from pathplan_cli.runs.outputs import write_via_tmp

    write_via_tmp(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def suite(
    sweep_dir: Annotated[Path, typer.Argument(help="Output of `pathplan sweep experiments/sweeps/suite.yaml`.")],
    index: Annotated[Path, typer.Option("--index", help="The suite's index.csv.")] = Path("worlds/suite/index.csv"),
    docs: DocsOpt = Path("docs"),
    note: Annotated[str, typer.Option("--note", help="A line on where and when it was run.")] = "",
    force: ForceOpt = False,
) -> None:
    """docs/suite-results.md and docs/suite-gain.png: the gain of learning per world of the suite."""
    from pathplan_cli.analysis import suite_report as sr
    from pathplan_cli.runs.outputs import write_via_tmp

    summary = _sweep_dir(sweep_dir) / "summary.csv"
    if not index.is_file():
        raise PathplanError(f"--index {index}: no such file")
    md, png = docs / "suite-results.md", docs / "suite-gain.png"
    _targets([md, png], "--docs", force)
    rows = sr.per_world(summary, index)
    if not rows:
        raise PathplanError(f"{summary}: no finished run with a gain")
    text = sr.document(rows, sr.episodes_of(summary), note)
    write_via_tmp(png, lambda tmp: sr.figure(rows, tmp))
    _write(md, text)
    out.print(text, highlight=False, markup=False, soft_wrap=True)


def weight_field(
    sweep_dir: Annotated[Path, typer.Argument(help="Output of `pathplan sweep experiments/sweeps/weight-field.yaml`.")],
    docs: DocsOpt = Path("docs"),
    no_figures: Annotated[bool, typer.Option("--no-figures", help="The tables and report.json only.")] = False,
    force: ForceOpt = False,
) -> None:
    """The weight-field study (docs/weight-field.md): tables printed and in SWEEP/report.md, every number
    in SWEEP/report.json, the figures into --docs."""
    from pathplan_cli.analysis import weight_field_report as wf

    sweep_dir = _sweep_dir(sweep_dir)
    names = ["weight-field-paths.png", "weight-field-learning.png"]
    names += [f"weight-field-box_and_door-{c}.png" for c in ("4x4", "8x8")]
    _targets([sweep_dir / "report.json", sweep_dir / "report.md"], "SWEEP", force)
    _targets([] if no_figures else [docs / n for n in names], "--docs", force)
    doc = wf.report(sweep_dir)
    text = wf.markdown(doc)
    _write(sweep_dir / "report.json", json.dumps(doc, indent=2))
    _write(sweep_dir / "report.md", text)
    out.print(text, highlight=False, markup=False, soft_wrap=True)
    if not no_figures:
        for f in wf.figures(sweep_dir, docs):
            out.print(f"wrote {f}", highlight=False)


def team(
    sweep_dirs: Annotated[
        list[Path], typer.Argument(help="Outputs of `pathplan sweep experiments/sweeps/team*.yaml`.")
    ],
    n_eval: EvalOpt = 2000,
    window: Annotated[
        int, typer.Option("--window", min=1, help="Episodes per window of the learning curve.")
    ] = 100_000,
    json_out: Annotated[
        Path | None, typer.Option("--json", help="Every run's record (docs/team-results.json).")
    ] = None,
    doc: Annotated[Path | None, typer.Option("--doc", help="Markdown file whose markers get the tables.")] = None,
    marker: Annotated[str, typer.Option("--marker", help="The markers' name: <!-- NAME:begin --> ... end.")] = "team",
    figures: Annotated[
        str | None, typer.Option("--figures", help="Draw docs/team_<world>[_SUFFIX]_*.png; '' for no suffix.")
    ] = None,
    docs: DocsOpt = Path("docs"),
    force: ForceOpt = False,
) -> None:
    """The team studies (docs/multi-robot.md): each run's team metrics at the initial and learned weights
    (--eval episodes, evaluation seed 1000 + seed), the deterministic paths, the tables by world and case."""
    from pathplan_cli.analysis import report as rp
    from pathplan_cli.analysis import team_report as tr

    dirs = [d for s in sweep_dirs for d in tr.run_dirs(_sweep_dir(s))]
    if doc is not None:
        _check_doc(doc, marker, force)
    if json_out is not None:
        _targets([json_out], "--json", force)
    if figures is not None:
        _targets(tr.figure_files(dirs, docs, figures), "--figures", force)
    results = []
    for d in dirs:
        results.append(tr.score(d, n_eval, window))
        r = results[-1]
        err.print(
            f"{r['world']} [{r['case']}] seed {r['seed']}: rr {r['before']['robot_robot_collision_rate']:.3f} -> "
            f"{r['after']['robot_robot_collision_rate']:.3f}, success {r['before']['success_rate']:.3f} -> "
            f"{r['after']['success_rate']:.3f}",
            highlight=False,
        )
    seeds = sorted({r["seed"] for r in results})
    learned = [r["episodes"] for r in results if r["case"] != tr.ORCA]
    header = (
        (f"Up to {max(learned):,} learning episodes per run (each table says), seeds " if learned else "ORCA, seeds ")
        + f"{', '.join(map(str, seeds))}; each metric over {n_eval:,} stochastic episodes (T = 5) per seed, evaluation "
        f"seed 1000 + seed, mean ± sd over seeds; `pathplan report team "
        f"{' '.join(str(s) for s in sweep_dirs)} --eval {n_eval}`.\n\n"
    )
    text = header + tr.tables(results)
    out.print(text, highlight=False, markup=False, soft_wrap=True)
    if json_out is not None:
        _write(json_out, json.dumps(results, indent=1))
    if doc is not None:
        _write(doc, rp.replace_block(doc.read_text(), marker, text)[0])
    if figures is not None:
        for f in tr.figures(results, docs, figures):
            out.print(f"wrote {f}", highlight=False)


def team_outcomes(
    results: Annotated[Path, typer.Argument(help="A --json file of `pathplan report team`.")] = Path(
        "docs/team-results-clip.json"
    ),
    n_eval: EvalOpt = 2000,
    b3: Annotated[list[float] | None, typer.Option("--b3", help="What-if: the learned b with b3 set (repeat).")] = None,
    worlds: Annotated[list[str] | None, typer.Option("--world", help="Only this world (repeat).")] = None,
) -> None:
    """What a team's reward pays for each outcome: the runs' evaluation episodes split by outcome."""
    from pathplan_cli.analysis import team_report as tr

    try:
        recs = json.loads(results.read_text())
        recs = [r for r in recs if not worlds or r["world"] in worlds]
        [(r["run_dir"], r["b_initial"], r["b_learned"], r["seed"]) for r in recs]
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise PathplanError(f"{results}: not a --json file of `pathplan report team` ({e})") from None
    out.print(tr.outcomes(recs, n_eval, b3 or []), highlight=False, markup=False, soft_wrap=True)


def team_study(
    sweep_dirs: Annotated[
        list[Path], typer.Argument(help="Outputs of `pathplan sweep` of team worlds (experiments/sweeps/team-*.yaml).")
    ],
    tunes: Annotated[
        list[Path] | None, typer.Option("--tunes", help="A folder of finished `pathplan tune` runs (repeat).")
    ] = None,
    n_eval: EvalOpt = 1000,
    json_out: Annotated[Path | None, typer.Option("--json", help="Every row (world, configuration, seed).")] = None,
    doc: Annotated[Path | None, typer.Option("--doc", help="Markdown file whose markers get the tables.")] = None,
    marker: Annotated[
        str, typer.Option("--marker", help="The markers' name: <!-- NAME:begin --> ... end.")
    ] = "team-study",
    figure: Annotated[Path | None, typer.Option("--figure", help="Success and contacts per configuration.")] = None,
    index: Annotated[
        Path | None, typer.Option("--index", help="A world suite's index.csv: one table per family, not per world.")
    ] = None,
    force: ForceOpt = False,
) -> None:
    """Every configuration x world of a team study (docs/multi-robot.md, "The study"): success, contacts,
    makespan and minimum distance over --eval stochastic episodes per seed, mean ± sd over seeds."""
    from pathplan_cli.analysis import report as rp
    from pathplan_cli.analysis import team_report as tr
    from pathplan_cli.analysis import team_study as ts
    from pathplan_cli.analysis.tune_report import records

    if index is not None and not index.is_file():
        raise PathplanError(f"--index {index}: no such file")
    for t in tunes or []:
        if not records(t):
            raise PathplanError(f"--tunes {t}: no finished tune in it (a folder with tune.json and result.json)")
    if doc is not None:
        _check_doc(doc, marker, force)
    _targets([p for p in (json_out, figure) if p is not None], "--json/--figure", force)
    dirs = [d for s in sweep_dirs for d in tr.run_dirs(_sweep_dir(s))]
    rows = ts.learned_rows([d for d in dirs if not tr.is_orca(d)], n_eval)
    err.print(f"scored {len(rows)} rows of the learned runs", highlight=False)
    orca = [ts.orca_row(d) for d in dirs if tr.is_orca(d)]
    for t in tunes or []:
        rows += ts.tune_rows(t, n_eval)
        err.print(f"scored the tunes in {t}", highlight=False)
    rows += orca
    shown = rows if index is None else ts.by_family(rows, index)
    header = (
        f"Each metric over {n_eval:,} stochastic episodes (T as learned) per seed, evaluation seed 1000 + seed "
        f"(ORCA: its sweep's own episodes and seed); mean ± sd over "
        + ("seeds" if index is None else "the family's worlds (each world's mean over seeds)")
        + "; goal: success ≥ 95 % and robot-robot contacts ≤ 1 % "
        + ("on every seed. " if index is None else "(goal met: on how many of the family's worlds). ")
        + f"`pathplan report team-study {' '.join(str(s) for s in sweep_dirs)}"
        + "".join(f" --tunes {t}" for t in tunes or [])
        + (f" --index {index}" if index is not None else "")
        + f" --eval {n_eval}`.\n\n"
    )
    text = header + ts.table(shown, "seeds" if index is None else "worlds")
    out.print(text, highlight=False, markup=False, soft_wrap=True)
    if json_out is not None:
        _write(json_out, json.dumps(rows, indent=1))
    if figure is not None:
        out.print(f"wrote {ts.figure(shown, figure)}", highlight=False)
    if doc is not None:
        _write(doc, rp.replace_block(doc.read_text(), marker, text)[0])


def tuning(
    spec: Annotated[Path, typer.Argument(help="A study of tunes (experiments/sweeps/tuning.yaml).")],
    out_dir: Annotated[Path, typer.Option("--out", "-o", help="The study's tunes.")] = Path("runs/tune-comparison"),
    doc: Annotated[
        Path | None,
        typer.Option("--doc", help="Markdown file whose tune markers get the tables (docs/tuning.md); default: none."),
    ] = None,
    docs: Annotated[
        Path | None, typer.Option("--docs", help="Folder the figures go to (default: --out, or docs with --doc).")
    ] = None,
    no_run: Annotated[bool, typer.Option("--no-run", help="Report the tunes there are; run none.")] = False,
    force: ForceOpt = False,
) -> None:
    """Run every tune of the study not yet finished (one at a time, resumable), then print its tables;
    with --doc, write them between its tune markers and the figures into --docs."""
    import hashlib
    import os
    import platform
    import time

    from pathplan_cli.analysis import report as rp
    from pathplan_cli.analysis import tune_report as tr
    from pathplan_cli.cli.learn import StopFlag
    from pathplan_cli.config.sweep import load_tune_study
    from pathplan_cli.runs import tune_study

    study = load_tune_study(spec)
    tune_study.check_study(study, out_dir)
    if doc is not None:
        docs = docs or Path("docs")
        _check_doc(doc, "tune", force)
    docs = docs or out_dir
    if not no_run:

        def done(d: Path, res, total: float) -> None:
            err.print(
                f"{time.strftime('%H:%M:%S')} {d.relative_to(out_dir)}: R {res.holdout['R']:.3f} used {res.used} "
                f"tune {res.wall_seconds:.1f}s total {total:.1f}s load {os.getloadavg()[0]:.2f}",
                highlight=False,
            )

        with StopFlag() as stop:
            tune_study.run_study(study, out_dir, done, stop)
        if stop():
            err.print("interrupted: run the same command again to finish the study")
            raise typer.Exit(130)
    recs = tr.records(out_dir)
    if not recs:
        raise PathplanError(f"--out {out_dir}: no finished tune to report")
    tr.fill_rates(recs, out_dir)
    fig1 = next((f for g in study.groups for f in g.files if Path(f).stem == "fig1" and Path(f).is_file()), None)
    sha = f" {os.path.relpath(fig1)} sha256 `{hashlib.sha256(Path(fig1).read_bytes()).hexdigest()}`." if fig1 else ""
    footer = (
        f"Tunes: {len(recs)}.{sha} Machine: {platform.machine()}, {os.cpu_count()} cores, Python "
        f"{platform.python_version()}; written {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}.\n"
    )
    together = list(dict.fromkeys(g.name for g in study.groups if len(g.files) > 1 or "/" not in g.name))
    alone = next((g.name.split("/")[0] for g in study.groups if "/" in g.name), None)
    text, files = tr.study_document(recs, together, tuple(study.spec.methods), docs, footer, alone)
    if doc is not None:
        _write(doc, rp.replace_block(doc.read_text(), "tune", text)[0])
    out.print(text, highlight=False, markup=False, soft_wrap=True)
    out.print("wrote " + ", ".join(str(f) for f in [*([doc] if doc else []), *files]), highlight=False, soft_wrap=True)


def group(wrap: Callable[[Callable], Callable]) -> typer.Typer:
    """The ``report`` command group; ``wrap`` turns library errors into exit code 2."""
    app = typer.Typer(help="The studies of docs/ from finished sweeps and tunes.", no_args_is_help=True)
    app.command("suite")(wrap(suite))
    app.command("weight-field")(wrap(weight_field))
    app.command("team")(wrap(team))
    app.command("team-outcomes")(wrap(team_outcomes))
    app.command("team-study")(wrap(team_study))
    app.command("tuning")(wrap(tuning))
    return app
