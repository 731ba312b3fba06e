"""One tune end to end: ``pathplan tune``'s run directory, the search, the held-out scores.

    OUT/
      worlds/<i>-<name>.yaml, experiment.yaml   the resolved inputs (every default written out)
      tune.json       the options as resolved (method, budget, seed, n, box, held-out size and seed)
      trace.csv       every evaluation: method, index, episodes used so far, score, then every weight
                      (b1, b2, b3, a team's b_rep / b_att, per-robot weights as east.b1, ...)
      holdout.csv     the weights the method holds at each checkpoint and their held-out R +- s.e.
      result.json     the returned weights, their held-out score (per world too, a team's metrics
                      with it), episodes used, wall time
      fig_tune.png    held-out R of the weights held against episodes used (analysis.tune_report)

The budget (:class:`pathplan_cli.learn.budget.Budget`) is charged before every
simulated episode of the tuner; the episodes the compiled runners actually
simulate are counted apart and must equal it. Held-out scores use the seed
``holdout_seed`` (default ``seed + HOLDOUT_OFFSET``), which no tuner sees, and
``holdout`` episodes per world: for each world it is what ``pathplan evaluate
WORLD -e OUT/experiment.yaml --weights b1,b2,b3 --episodes holdout --seed
holdout_seed`` reports as the stochastic mean R (a team's: its stochastic metrics, with
the tuned weights written into the experiment).
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import json
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from pathplan_cli.config import Experiment, World, dump
from pathplan_cli.config.limits import MAX_EPISODES
from pathplan_cli.errors import PathplanError
from pathplan_cli.learn import scoring, tuners
from pathplan_cli.learn.budget import Budget
from pathplan_cli.runs.executors import Executor
from pathplan_cli.runs.outputs import run_files
from pathplan_cli.runs.rundir import write_atomic

MAX_SCORE_EPISODES = 10_000_000
"""Most episodes per world in one score (``--episodes-per-eval``, ``--holdout``): their rows are held in memory, ~80 bytes each."""
HOLDOUT_OFFSET = 1_000_000
"""Held-out seed = tune seed + this, unless given: a seed no method of the tune uses."""
TUNE_FILES = ("tune.json", "trace.csv", "holdout.csv", "result.json")
TRACE_FIELDS = ("method", "index", "episodes_used", "score")
"""trace.csv's first columns; a column per tuned weight follows (``scoring.weight_names``)."""
HOLDOUT_FIELDS = ("method", "episodes_used")
"""holdout.csv's first columns; a column per tuned weight, then ``R``, ``se``."""


@dataclass(frozen=True)
class Spec:
    """A tune's options. ``n``: episodes per world per score; ``box``: (lo, hi) for every weight."""

    method: str
    budget: int
    seed: int = 0
    n: int = 100
    box: tuple[float, float] = (0.01, 100.0)
    holdout: int = 10_000
    holdout_seed: int | None = None

    @property
    def held_seed(self) -> int:
        return self.seed + HOLDOUT_OFFSET if self.holdout_seed is None else self.holdout_seed


@dataclass
class Result:
    """``weights``: the returned weights in the runners' shape (a list, or a list of rows)."""

    spec: Spec
    weights: list
    holdout: dict[str, Any]
    used: int
    simulated: int
    holdout_episodes: int
    evaluations: int
    n_per_eval: int
    wall_seconds: float
    files: list[Path] = field(default_factory=list)


def check(spec: Spec, n_worlds: int, x0: np.ndarray) -> int:
    """Refuse bad options naming the option; returns the episodes per world per score actually used.

    ``x0``: the start weights (:func:`pathplan_cli.learn.scoring.start_weights`), any shape. The
    method's own limits are its registry entry's (:mod:`pathplan_cli.learn.tuners`)."""
    method = tuners.get(spec.method)
    lo, hi = spec.box
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        raise PathplanError(f"--box {lo:g},{hi:g}: empty or inverted box; give 0 < LO < HI, e.g. --box 0.01,100")
    if not 1 <= spec.n <= MAX_SCORE_EPISODES:
        raise PathplanError(f"--episodes-per-eval {spec.n}: must be at least 1 and at most {MAX_SCORE_EPISODES:,}")
    if not 2 <= spec.holdout <= MAX_SCORE_EPISODES:
        raise PathplanError(
            f"--holdout {spec.holdout}: must be at least 2 (a standard error needs two episodes) "
            f"and at most {MAX_SCORE_EPISODES:,}"
        )
    if not method.least_budget <= spec.budget <= MAX_EPISODES:
        raise PathplanError(
            f"--budget {spec.budget}: must be at least {method.least_budget} and at most {MAX_EPISODES:,}"
        )
    method.limits(spec.budget, spec.n, n_worlds, spec.box, np.asarray(x0, float))
    return method.episodes_per_eval(spec.n, spec.budget, n_worlds)


def checkpoints(budget: int) -> list[int]:
    """0, then 1, 3, 10, 30, ... thousand episodes below ``budget``, then ``budget``."""
    out, k = [0], 0
    while True:
        c = (1000, 3000)[k % 2] * 10 ** (k // 2)
        if c >= budget:
            break
        out.append(c)
        k += 1
    return out if budget == 0 else [*out, budget]


def _sha(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


def check_out(out: Path) -> None:
    """``--out`` must be new or hold no tune and no file of a run: nothing is ever overwritten."""
    if out.exists() and not out.is_dir():
        raise PathplanError(f"--out {out}: exists and is not a directory")
    found = [f for f in TUNE_FILES if (out / f).exists()]
    if found:
        raise PathplanError(f"--out {out}: already holds a tune ({', '.join(found)}); choose a new directory")
    run = run_files(out)
    if run:
        raise PathplanError(
            f"--out {out}: holds files of a run ({', '.join(run[:3])}{', ...' if len(run) > 3 else ''}), "
            "which are never an output; choose a new directory"
        )


def write_inputs(out: Path, worlds: list[World], experiment: Experiment, spec: Spec, n: int) -> None:
    (out / "worlds").mkdir(parents=True, exist_ok=True)
    names = []
    for i, w in enumerate(worlds):
        text = dump(w)
        name = f"worlds/{i:02d}-{w.name}.yaml"
        write_atomic(out / name, text)
        names.append({"file": name, "name": w.name, "sha256": _sha(text)})
    write_atomic(out / "experiment.yaml", dump(experiment))
    doc = {**asdict(spec), "holdout_seed": spec.held_seed, "episodes_per_eval_used": n, "worlds": names}
    write_atomic(out / "tune.json", json.dumps(doc, indent=2))


class _Csv:
    """A CSV file written row by row and flushed, so an interrupted tune keeps its trace."""

    def __init__(self, path: Path, fields: tuple[str, ...]) -> None:
        self.f = open(path, "w", newline="", encoding="utf-8")
        self.w = csv.writer(self.f)
        self.w.writerow(fields)

    def row(self, *values: Any) -> None:
        self.w.writerow([repr(v) if isinstance(v, float) else v for v in values])
        self.f.flush()

    def close(self) -> None:
        self.f.close()


def score_job(job: tuple, report: Callable, stop: Callable) -> tuple[float, int]:
    """One candidate's score in an executor's worker: ``(mean R over worlds, episodes simulated)``."""
    worlds, experiment, weights, n, seed = job
    key = _sha(dump(experiment) + "".join(dump(w) for w in worlds))
    ws = _CACHE.get(key)
    if ws is None:
        ws = _CACHE[key] = scoring.Worlds(worlds, experiment)
    before = ws.simulated
    s = ws.score(np.asarray(weights, float), n, seed)
    return s.mean, ws.simulated - before


_CACHE: dict[str, scoring.Worlds] = {}


def _batch_scorer(ws: scoring.Worlds, n: int, seed: int, executor: Executor | None, remote: list[int]) -> Callable:
    """Score candidates here (one worker) or as executor jobs, adding remote episodes to ``remote[0]``."""
    if executor is None or executor.workers == 1:
        return lambda cands: [ws.score(b, n, seed).mean for b in cands]

    def batch(cands: list[np.ndarray]) -> list[float]:
        jobs = [(ws.worlds, ws.experiment, np.asarray(b, float).tolist(), n, seed) for b in cands]
        results: dict[int, Any] = {}
        executor.run(score_job, jobs, lambda *a: None, lambda i, r, e: results.update({i: r if e is None else e}))
        for i in range(len(jobs)):
            if not isinstance(results.get(i), tuple):
                raise PathplanError(f"an evaluation failed in its worker: {results.get(i)}")
        remote[0] += sum(results[i][1] for i in range(len(jobs)))
        return [results[i][0] for i in range(len(jobs))]

    return batch


def tune(
    worlds: list[World],
    experiment: Experiment,
    spec: Spec,
    out: Path,
    executor: Executor | None = None,
    on_progress: Callable[[int, int, float | None], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
    prepared: scoring.Worlds | None = None,
    plots: bool = True,
) -> Result:
    """Run one tune into ``out`` (new, or without a tune in it) and score its result on held-out episodes.

    ``on_progress(used, budget, best_score)`` after every evaluation or REINFORCE turn. ``executor``
    (with more than one worker) scores candidates in parallel; its workers are kept for the whole tune.
    """
    x0 = scoring.start_weights(worlds, experiment)
    n = check(spec, len(worlds), x0)
    check_out(out)
    ws = prepared or scoring.Worlds(worlds, experiment)
    ws.check(x0)
    out.mkdir(parents=True, exist_ok=True)
    write_inputs(out, worlds, experiment, spec, n)
    method = tuners.get(spec.method)
    budget = Budget(method.spends(spec.budget))
    trace = _Csv(out / "trace.csv", (*TRACE_FIELDS, *ws.names))
    rows: list[tuple[int, np.ndarray, float]] = []  # (used, weights held, score) after every evaluation
    best = [-math.inf]
    t0 = time.perf_counter()
    sim0, remote = ws.simulated, [0]

    def record(index: int, used: int, b: np.ndarray, score: float, held: np.ndarray) -> None:
        trace.row(spec.method, index, used, score, *(float(x) for x in np.ravel(b)))
        rows.append((used, np.array(held, float), score))
        best[0] = max(best[0], score)
        if on_progress is not None:
            on_progress(used, budget.total, best[0])

    task = tuners.Task(
        ws, budget, spec.seed, spec.box, x0, n, _batch_scorer(ws, n, spec.seed, executor, remote), record, should_stop
    )
    try:
        with executor if executor is not None else contextlib.nullcontext():
            final = method.run(task)
    finally:
        trace.close()
    simulated = ws.simulated - sim0 + remote[0]
    if simulated != budget.used or budget.used > spec.budget:
        raise AssertionError(f"budget accounting: {simulated} episodes simulated, {budget.used} charged")
    wall = time.perf_counter() - t0

    # Held-out: the weights held at every checkpoint (the experiment's before any evaluation), cached by value.
    cache: dict[bytes, scoring.Score] = {}
    h0 = ws.simulated

    def held_out(b: np.ndarray) -> scoring.Score:
        key = np.asarray(b, float).tobytes()
        if key not in cache:
            cache[key] = ws.score(b, spec.holdout, spec.held_seed)
        return cache[key]

    hold = _Csv(out / "holdout.csv", (*HOLDOUT_FIELDS, *ws.names, "R", "se"))
    try:
        for c in checkpoints(budget.used):
            held_b = x0
            for used, b, _ in rows:
                if used <= c:
                    held_b = b
            if c == budget.used:
                held_b = final
            s = held_out(held_b)
            hold.row(spec.method, c, *(float(x) for x in np.ravel(held_b)), s.mean, s.se)
    finally:
        hold.close()
    final_score = held_out(final)
    result = Result(
        spec=spec,
        weights=ws.shaped(final).tolist(),
        holdout={
            "R": final_score.mean,
            "se": final_score.se,
            "per_world": {
                w.name: {"R": m, "se": e, **({"team": final_score.team[k]} if k in final_score.team else {})}
                for k, (w, m, e) in enumerate(zip(worlds, final_score.per_world, final_score.per_world_se))
            },
            "collision_rate": final_score.collision_rate,
            "arrival_rate": final_score.arrival_rate,
            "episodes_per_world": spec.holdout,
            "seed": spec.held_seed,
        },
        used=budget.used,
        simulated=simulated,
        holdout_episodes=ws.simulated - h0,
        evaluations=len(rows),
        n_per_eval=n,
        wall_seconds=wall,
    )
    doc = {k: v for k, v in asdict(result).items() if k not in ("files", "spec")}
    doc["method"], doc["budget"], doc["seed"] = spec.method, spec.budget, spec.seed
    doc["weight_names"] = ws.names
    write_atomic(out / "result.json", json.dumps(doc, indent=2))
    result.files = [out / f for f in ("trace.csv", "holdout.csv", "result.json")]
    if plots:
        from pathplan_cli.analysis.tune_report import curve_figure, read_holdout

        fig = out / "fig_tune.png"
        curve_figure({spec.method: read_holdout(out / "holdout.csv")}, fig, title=", ".join(w.name for w in worlds[:3]))
        result.files.append(fig)
    return result


def estimate_seconds(ws: scoring.Worlds, spec: Spec, probe: int = 500) -> float:
    """Projected wall time of the tune and its held-out scoring, from a short probe on every world.

    The probe scores the experiment's weights; candidates far from them can make longer
    episodes (a robot that never arrives runs ``max_steps``), so a black-box tune may take
    up to a few times longer than projected."""
    x0 = ws.x0
    s0 = ws.simulated
    ws.score(x0, 1, spec.seed)  # warm-up: compiling, caches
    times = []
    for k in range(2):  # the faster of two: a busy machine's hiccup is not the tune's speed
        t0 = time.perf_counter()
        ws.score(x0, probe, spec.seed + 1 + k)
        times.append(time.perf_counter() - t0)
    per_episode = min(times) / (probe * len(ws))
    ws.simulated = s0  # the probe is not the tune's
    budget = tuners.get(spec.method).spends(spec.budget)
    held = (len(checkpoints(budget)) + 1) * spec.holdout * len(ws)  # an upper bound: repeated weights are scored once
    return per_episode * (budget + held)
