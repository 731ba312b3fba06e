"""A study of tunes (``experiments/sweeps/tuning.yaml``): every method and seed at each budget on
each set of worlds, one tune at a time through :func:`pathplan_cli.runs.tune.tune`.

    OUT/<group>/fixed-s<seed>/               the untuned weights scored on the held-out episodes
    OUT/<group>/<budget>/<method>-s<seed>/   one tune directory (``pathplan tune``'s)

A tune with its ``result.json`` is kept; one without (a stopped tune) is removed and run again.
Progress goes to a callback; nothing is printed.
"""

from __future__ import annotations

import json
import shutil
import time
from collections.abc import Callable
from pathlib import Path

from pathplan_cli import config
from pathplan_cli.config.sweep import TuneStudy
from pathplan_cli.errors import PathplanError
from pathplan_cli.learn.scoring import Worlds, start_weights
from pathplan_cli.runs import tune as tn


def tune_dirs(study: TuneStudy, out: Path) -> list[tuple[Path, list[str], tn.Spec]]:
    """Every tune of the study in the order run: its directory, world files and options."""
    todo = []
    for g in study.groups:
        for budget in g.budgets:
            for seed in study.spec.seeds:
                for method in ("fixed", *study.spec.methods):
                    d = out / g.name / (f"fixed-s{seed}" if method == "fixed" else f"{budget}/{method}-s{seed}")
                    spec = tn.Spec(method, 0 if method == "fixed" else budget, seed, g.n, g.box, holdout=g.holdout)
                    if all(d != t[0] for t in todo):
                        todo.append((d, g.files, spec))
    return todo


def check_study(study: TuneStudy, out: Path) -> None:
    """Every tune's options checked as ``pathplan tune`` checks them, before the first tune runs;
    an error names the spec and the tune."""
    x0: dict[tuple[str, ...], object] = {}
    for d, files, spec in tune_dirs(study, out):
        key = tuple(files)
        if key not in x0:
            x0[key] = start_weights([config.load_world(f) for f in files], study.experiment)
        try:
            tn.check(spec, len(files), x0[key])
        except PathplanError as err:
            raise PathplanError(f"{study.source}: the tune {d.relative_to(out)}: {err}") from None


def run_study(
    study: TuneStudy,
    out: Path,
    on_done: Callable[[Path, tn.Result, float], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> int:
    """Run every tune of ``study`` not yet finished under ``out``; -> how many were run."""
    prepared: dict[tuple[str, ...], Worlds] = {}
    ran = 0
    for d, files, spec in tune_dirs(study, out):
        if (d / "result.json").exists():
            continue
        if should_stop is not None and should_stop():
            break
        if d.exists():
            shutil.rmtree(d)  # a stopped tune: run it again
        worlds = [config.load_world(f) for f in files]
        ws = prepared.setdefault(tuple(files), Worlds(worlds, study.experiment))
        t0 = time.perf_counter()
        res = tn.tune(worlds, study.experiment, spec, d, prepared=ws, plots=False)
        total = time.perf_counter() - t0
        doc = json.loads((d / "result.json").read_text())
        doc["total_seconds"] = total  # tuning and held-out scoring
        (d / "result.json").write_text(json.dumps(doc, indent=2))
        ran += 1
        if on_done is not None:
            on_done(d, res, total)
    return ran
