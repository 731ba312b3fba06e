"""A sweep's speed-up with two workers: ``python benchmarks/bench_sweep.py``.

Issue 21's target: a sweep of 8 fig1 runs on 2 workers takes at most 1/1.8 of
its time on 1. The spec (written to a temporary directory): ``worlds: [fig1]``,
``--episodes`` episodes per run, ``learning.seed`` 0 .. ``--runs`` - 1. Each
measurement is the wall time of the whole command from an empty ``--out``

    pathplan sweep SPEC --out OUT --executor EXECUTOR --workers W --quiet --no-plots

(start-up, the estimate's probe, every run with its log, checkpoint and
``before.json``, the summary), ``W`` = 1 then 2, alternated ``--repeats``
times; the 1-minute load average before each is printed with it, since on a
shared machine a second core that is busy says nothing of the executor. The
median of each ``W`` and their ratio are printed last (``--json``: as JSON),
and every command's final weights are checked to be the same, bit for bit.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGET = 1.8


def spec_text(runs: int, episodes: int) -> str:
    seeds = ", ".join(str(s) for s in range(runs))
    return f"name: bench\nworlds: [fig1]\nepisodes: {episodes}\nwindow: 1000\ngrid:\n  learning.seed: [{seeds}]\n"


def final_weights(out: Path) -> dict[str, list[float]]:
    return {
        str(f.parent.relative_to(out)): json.loads(f.read_text())["final"] for f in sorted(out.glob("*/*/weights.json"))
    }


def one(spec: Path, out: Path, executor: str, workers: int) -> tuple[float, dict]:
    cmd = [sys.executable, "-m", "pathplan_cli", "sweep", str(spec), "--out", str(out), "--executor", executor,
           "--workers", str(workers), "--quiet", "--no-plots"]  # fmt: skip
    t0 = time.perf_counter()
    res = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if res.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({res.returncode}):\n{res.stderr[-3000:]}")
    return wall, final_weights(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=8, help="runs in the sweep (default 8)")
    ap.add_argument("--episodes", type=int, default=100_000, help="episodes per run (default 100,000)")
    ap.add_argument("--repeats", type=int, default=3, help="times each worker count is measured (default 3)")
    ap.add_argument("--executor", choices=("pool", "ray"), default="pool", help="the executor of both (default pool)")
    ap.add_argument("--json", action="store_true", help="print the result as JSON")
    a = ap.parse_args()
    walls: dict[int, list[float]] = {1: [], 2: []}
    reference = None
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        spec = Path(tmp) / "bench.yaml"
        spec.write_text(spec_text(a.runs, a.episodes))
        for r in range(a.repeats):
            for w in (1, 2):
                load = os.getloadavg()[0]
                wall, weights = one(spec, Path(tmp) / f"out-{r}-{w}", a.executor, w)
                reference = reference or weights
                if weights != reference or len(weights) != a.runs:
                    raise SystemExit(f"repeat {r}, {w} workers: other final weights than the first command's")
                walls[w].append(wall)
                if not a.json:
                    print(f"repeat {r + 1}: {w} worker{'s' * (w > 1)}: {wall:6.1f} s (load before {load:.1f})")
    m1, m2 = statistics.median(walls[1]), statistics.median(walls[2])
    result = {
        "runs": a.runs, "episodes": a.episodes, "executor": a.executor, "repeats": a.repeats,
        "wall_1": walls[1], "wall_2": walls[2], "median_1": m1, "median_2": m2, "speedup": m1 / m2,
        "target": TARGET, "cpus": os.cpu_count(),
    }  # fmt: skip
    if a.json:
        print(json.dumps(result, indent=2))
    else:
        verdict = "meets" if m1 / m2 >= TARGET else "misses"
        print(f"median: 1 worker {m1:.1f} s, 2 workers {m2:.1f} s: {m1 / m2:.2f}x ({verdict} the {TARGET}x target)")


if __name__ == "__main__":
    main()
