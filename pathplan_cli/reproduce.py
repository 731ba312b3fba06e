"""The paper's experiment (Sect. 4) for several seeds, and its comparison table.

:func:`reproduce` makes (or continues) one run per seed under ``out/``, runs
them on a process pool, reads their logs, and scores them against what the
paper reports (``shared/MODEL.md``, "What the paper reports"):

1. the deterministic path at the initial weights collides at about t = 15
   (13-17) and arrives within about 20 steps;
2. the mean R of the first window is close to the paper's 4.35 (within 0.6);
3. the mean R of the last window is >= 8.0, most of the gain from R_dist,
   with b3 growing over the run;
4. the deterministic path at the learned weights does not collide and arrives
   no later than at the initial weights.

The comparison is returned as data and as Markdown; nothing is printed.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pathplan_cli import runs, training
from pathplan_cli.config import Experiment, World
from pathplan_cli.evaluate import deterministic
from pathplan_cli.objective import Scene
from pathplan_cli.sweep import run_jobs

PAPER = {
    "R_before": 4.35,
    "R_after": 8.17,
    "collision_time": 15,
    "wall_time": "17 h (SUN Ultra 30, 248 MHz UltraSPARC-II)",
}


@dataclass
class SeedResult:
    seed: int
    run_dir: Path
    episodes: int
    window: int
    wall_seconds: float | None
    initial: list[float]
    final: list[float]
    first: dict[str, float]  # mean R, R_time, R_dist over the first window
    last: dict[str, float]  # ... over the last window
    b3_growth: float  # b3 at the end minus b3 at the start
    det_before: dict
    det_after: dict

    def criteria(self) -> dict[str, bool]:
        before, after = self.det_before, self.det_after
        first_coll = before["collision_steps"][0] if before["collision_steps"] else None
        gain_R = self.last["R"] - self.first["R"]
        gain_dist = 0.5 * (self.last["R_dist"] - self.first["R_dist"])  # c2 = 0.5: its share of R
        return {
            "1 collides at t=13-17, arrives <= ~20": first_coll is not None
            and 13 <= first_coll <= 17
            and before["arrival_time"] is not None
            and before["arrival_time"] <= 22,
            "2 first-window R = 4.35 ± 0.6": abs(self.first["R"] - PAPER["R_before"]) <= 0.6,
            "3 last-window R >= 8, gain mostly R_dist, b3 grows": self.last["R"] >= 8.0
            and gain_dist > 0.5 * gain_R
            and self.b3_growth > 0,
            "4 learned path: no collision, no later": not after["collision_steps"]
            and after["arrival_time"] is not None
            and before["arrival_time"] is not None
            and after["arrival_time"] <= before["arrival_time"],
        }


def _det(scene: Scene, exp: Experiment, b) -> dict:
    ep = deterministic(scene, exp, np.asarray(b, float))
    return {
        "arrival_time": ep.arrival_time,
        "collision_steps": list(ep.collision_steps),
        "min_clearance": ep.min_clearance,
        "R": ep.R,
    }


def prepare(
    world: World, experiment: Experiment, seeds: list[int], out: Path, episodes: int | None = None
) -> list[Path]:
    """One run directory per seed under ``out`` (kept if it already exists: resumed or skipped)."""
    dirs = []
    for s in seeds:
        d = out / f"seed-{s}"
        if not (d / "experiment.yaml").exists():
            learning = {"seed": s} if episodes is None else {"seed": s, "episodes": episodes}
            exp = experiment.model_copy(update={"learning": experiment.learning.model_copy(update=learning)})
            training.start(world, exp, d)
        dirs.append(d)
    return dirs


def summarise(run_dir: Path, window: int) -> SeedResult:
    """Score one finished run from its log and its inputs."""
    from pathplan_cli.log import read_log

    world, exp = runs.load_inputs(run_dir)
    log = read_log(run_dir)
    w = min(window, max(1, len(log.R) // 2))
    first = {k: float(getattr(log, k)[:w].mean()) for k in ("R", "R_time", "R_dist")}
    last = {k: float(getattr(log, k)[-w:].mean()) for k in ("R", "R_time", "R_dist")}
    weights = runs.load_weights(run_dir)
    scene = Scene.build(world, exp)
    return SeedResult(
        seed=exp.learning.seed,
        run_dir=run_dir,
        episodes=int(len(log.R)),
        window=w,
        wall_seconds=weights.get("wall_seconds"),
        initial=weights["initial"],
        final=weights["final"],
        first=first,
        last=last,
        b3_growth=float(weights["final"][2] - weights["initial"][2]),
        det_before=_det(scene, exp, weights["initial"]),
        det_after=_det(scene, exp, weights["final"]),
    )


def reproduce(
    world: World,
    experiment: Experiment,
    seeds: list[int],
    out: Path,
    *,
    episodes: int | None = None,
    window: int = 10_000,
    workers: int | None = None,
) -> list[SeedResult]:
    """Run (or finish) every seed, then score each run."""
    dirs = prepare(world, experiment, seeds, out, episodes)
    run_jobs(dirs, workers)
    return [summarise(d, window) for d in dirs]


def _ms(values: list[float], nd: int = 2) -> str:
    a = np.asarray(values, float)
    if len(a) == 1:
        return f"{a[0]:.{nd}f}"
    return f"{a.mean():.{nd}f} ± {a.std(ddof=1):.{nd}f}"


def _times(results: list[SeedResult], key: str, field: str) -> str:
    vals = []
    for r in results:
        d = getattr(r, key)
        v = d[field]
        if field == "collision_steps":
            v = ", ".join(map(str, v)) or "none"
        vals.append("timeout" if v is None else str(v))
    return " / ".join(vals) if len(set(vals)) > 1 else vals[0]


def table(results: list[SeedResult], bench_seconds: float | None = None, machine: str = "") -> str:
    """Paper vs this project, as Markdown (mean ± sd over seeds; per-seed values joined by /)."""
    n = len(results)
    seeds = ", ".join(str(r.seed) for r in results)
    walls = [r.wall_seconds for r in results if r.wall_seconds is not None]
    w = results[0].window
    rows = [
        (f"mean R, first {w:,} episodes", "4.35", _ms([r.first["R"] for r in results])),
        (f"mean R, last {w:,} episodes", "8.17", _ms([r.last["R"] for r in results])),
        (
            "R_time, first → last",
            '(not given; "almost no change")',
            f"{_ms([r.first['R_time'] for r in results])} → {_ms([r.last['R_time'] for r in results])}",
        ),
        (
            "R_dist, first → last",
            '(not given; "the increase comes from R_dist")',
            f"{_ms([r.first['R_dist'] for r in results])} → {_ms([r.last['R_dist'] for r in results])}",
        ),
        ("final b1", "(Fig. 4, lost)", _ms([r.final[0] for r in results], 3)),
        ("final b2", "(Fig. 4, lost)", _ms([r.final[1] for r in results], 3)),
        ("final b3", '(Fig. 4, lost; "grew gradually")', _ms([r.final[2] for r in results], 3)),
        (
            "collision of the unlearned deterministic path",
            "t = 15",
            "t = " + _times(results, "det_before", "collision_steps"),
        ),
        ("collisions of the learned deterministic path", "none", _times(results, "det_after", "collision_steps")),
        (
            "arrival time, unlearned → learned",
            '(not given; "without delaying")',
            f"{_times(results, 'det_before', 'arrival_time')} → {_times(results, 'det_after', 'arrival_time')}",
        ),
    ]
    if walls:
        n_ep = results[0].episodes
        label = "wall time for 10^6 episodes" if n_ep == 1_000_000 else f"wall time for {n_ep:,} episodes"
        paper = PAPER["wall_time"] + (" for 10^6" if n_ep != 1_000_000 else "")
        per_run = f"{_ms(walls, 1)} s per run, two runs at a time ({machine})"
        rows.append((label, paper, per_run))
    if bench_seconds is not None:
        rows.append(("projected by `pathplan bench`", "", f"{bench_seconds:.0f} s"))
    lines = [
        f"| quantity | paper | this project ({n} seed{'s' if n > 1 else ''}: {seeds}) |",
        "| --- | --- | --- |",
    ]
    lines += [f"| {a} | {b} | {c} |" for a, b, c in rows]
    lines.append("")
    lines.append("| seed | " + " | ".join(next(iter([r.criteria() for r in results])).keys()) + " |")
    lines.append("| --- |" + " --- |" * 4)
    for r in results:
        lines.append(f"| {r.seed} | " + " | ".join("yes" if ok else "**no**" for ok in r.criteria().values()) + " |")
    return "\n".join(lines) + "\n"
