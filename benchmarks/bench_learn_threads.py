"""Where a logged ``learn``'s time goes, thread by thread: ``python benchmarks/bench_learn_threads.py``.

One run of ``runs.training.train`` (what ``pathplan learn`` calls; its log, checkpoints and
health checks) of ``--episodes`` fig1 episodes in a temporary directory, after an untimed
warm-up. Printed: the wall time of ``train``; the main thread's CPU time inside the compiled
loop and outside it (the sinks, the draws, the per-chunk set-up); the other threads' CPU time
(the process's less the main thread's: the log writer's). The writer runs beside the loop (numba's ``nogil``), so on a machine with a free second
core the wall time is about the main thread's, and ``overlap`` = (main + writer CPU - wall) /
writer CPU is the share of the writer hidden behind the loop (near 1 idle; it says little at a
load average above the core count, where both threads wait for the CPU).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    from pathplan_cli.config import load_experiment, load_world, with_overrides
    from pathplan_cli.runs import training

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--world", default=str(ROOT / "worlds" / "fig1.yaml"))
    ap.add_argument("--episodes", type=int, default=200_000)
    args = ap.parse_args()
    world = load_world(args.world)
    exp = with_overrides(load_experiment(ROOT / "experiments" / "paper.yaml"), episodes=args.episodes)
    with tempfile.TemporaryDirectory() as tmp:
        warm = with_overrides(exp, episodes=2000)
        training.train(training.create_run(world, warm, Path(tmp) / "warm"))
        built = training.preflight(world, exp, training.TrainOptions().path_every, Path(tmp))
        inside = [0.0]

        def timed(*a):
            c = time.thread_time()
            built.runner(*a)
            inside[0] += time.thread_time() - c

        timed_built = training.Built(built.scene, timed, built.note, built.estimate)
        run_dir = training.create_run(world, exp, Path(tmp) / "run")
        load = os.getloadavg()[0]
        t0, c0, p0 = time.perf_counter(), time.thread_time(), time.process_time()
        training.train(run_dir, built=timed_built)
        wall, main_cpu = time.perf_counter() - t0, time.thread_time() - c0
        w_cpu = time.process_time() - p0 - main_cpu
    n = args.episodes
    print(f"{n:,} episodes, load average before {load:.2f}")
    print(f"wall {wall:.2f} s ({wall / n * 1e6:.1f} us/episode)")
    print(f"main thread CPU {main_cpu:.2f} s: in the loop {inside[0]:.2f} s, outside {main_cpu - inside[0]:.2f} s")
    print(f"writer thread CPU {w_cpu:.2f} s ({w_cpu / n * 1e6:.1f} us/episode)")
    print(f"overlap {(main_cpu + w_cpu - wall) / w_cpu:.2f} of the writer")


if __name__ == "__main__":
    main()
