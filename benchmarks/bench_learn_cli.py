"""A real ``pathplan learn`` against another tree's, side by side: ``python benchmarks/bench_learn_cli.py --base DIR``.

Issue 21's target: ``pathplan learn worlds/fig1.yaml`` (10^6 episodes, every episode
logged, checkpoints) in at most 30 s wall on an idle machine, and at least 1.5 times
as fast as the code before. Each measurement is the whole command from an empty
``--out``, figures off (``--no-plots``, ``-q``): start-up, the estimate's probe, the
compiled loop (from numba's cache: one untimed warm-up run of each tree first), the
MCAP log and the checkpoints. This tree and each ``--base`` (a tree holding its own
``pathplan_cli/``, e.g. ``git archive 5c5d35a | tar -x -C DIR``; repeat the option to
time several) alternate, each ``--repeats`` times; the wall and CPU time (user +
system of the command) of each run and the 1-minute load average before it are
printed, then the medians and each base's ratio to this tree, and every tree's final
weights are checked to be equal bit for bit.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]


def run(tree: Path, world: Path, episodes: int, out: Path) -> tuple[float, float, list[float]]:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    cmd = [sys.executable, "-m", "pathplan_cli", "learn", str(world), "-n", str(episodes)]
    cmd += ["--out", str(out), "-q", "--no-plots"]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    subprocess.run(cmd, env=env, cwd=tree, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    final = json.loads((out / "weights.json").read_text())["final"]
    return wall, cpu, final


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", type=Path, action="append", required=True, help="a tree to compare against (repeatable)")
    ap.add_argument("--world", default="worlds/fig1.yaml", help="world file, relative to each tree (default fig1)")
    ap.add_argument("--episodes", type=int, default=1_000_000, help="episodes per run (default 10^6)")
    ap.add_argument("--repeats", type=int, default=3, help="runs of each tree (default 3)")
    args = ap.parse_args()
    trees = {"this": HERE} | {f"base {b}": b.resolve() for b in args.base}
    times: dict[str, list[tuple[float, float]]] = {k: [] for k in trees}
    finals = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, tree in trees.items():  # warm numba's cache of each tree, untimed
            run(tree, tree / args.world, 1000, Path(tmp) / f"warm-{name}")
        for i in range(args.repeats):
            for name, tree in trees.items():
                out = Path(tmp) / f"{name}-{i}"
                load = os.getloadavg()[0]
                wall, cpu, finals[name] = run(tree, tree / args.world, args.episodes, out)
                times[name].append((wall, cpu))
                print(f"{name}: {wall:6.1f} s wall, {cpu:6.1f} s CPU (load before {load:.2f})", flush=True)
                shutil.rmtree(out)
    med = {k: (statistics.median(w for w, _ in v), statistics.median(c for _, c in v)) for k, v in times.items()}
    for k, (w, c) in med.items():
        print(f"median {k}: {w:.1f} s wall, {c:.1f} s CPU")
    for k in trees:
        if k != "this":
            print(f"{k} / this: {med[k][0] / med['this'][0]:.2f} wall, {med[k][1] / med['this'][1]:.2f} CPU")
    print("final weights equal bit for bit:", all(f == finals["this"] for f in finals.values()))


if __name__ == "__main__":
    main()
