"""Benchmark the compiled learning loop: ``python benchmarks/bench_learn.py --world fig1``.

Prints one table of :func:`pathplan_cli.runs.bench.bench_learn`'s numbers. The
target is <= 4 ns per candidate per step and 10^6 episodes of
``worlds/fig1.yaml`` in <= 60 s.
"""

from __future__ import annotations

import argparse

from pathplan_cli.config import load_experiment, load_world
from pathplan_cli.runs.bench import bench_learn

ROWS = [
    ("world", "world", "{}"),
    ("experiment", "experiment", "{}"),
    ("K", "candidates K", "{}"),
    ("mean_steps", "mean steps / episode", "{:.2f}"),
    ("episodes_per_s", "episodes / s (best)", "{:,.0f}"),
    ("median_episodes_per_s", "episodes / s (median)", "{:,.0f}"),
    ("us_per_step", "us / step", "{:.3f}"),
    ("ns_per_candidate_step", "ns / candidate / step", "{:.3f}"),
    ("cpu_ns_per_candidate_step", "ns / candidate / step (CPU time)", "{:.3f}"),
    ("projected_s_1e6", "projected s for 10^6 episodes", "{:.1f}"),
    ("table_cells", "table cells", "{:,}"),
    ("compile_s", "first call (compile/cache) s", "{:.2f}"),
    ("load_avg", "load average (1 min)", "{}"),
]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--world", default="fig1", help="world file or bundled name (default fig1)")
    ap.add_argument("--experiment", default="paper", help="experiment file or bundled name (default paper)")
    ap.add_argument("--episodes", type=int, default=20_000, help="episodes per repeat (default 20000)")
    ap.add_argument("--repeats", type=int, default=3, help="timed repeats; the best is reported (default 3)")
    args = ap.parse_args(argv)
    r = bench_learn(load_world(args.world), load_experiment(args.experiment), args.episodes, args.repeats)
    width = max(len(label) for _, label, _ in ROWS)
    for key, label, fmt in ROWS:
        value = r[key]
        print(f"{label:<{width}}  {fmt.format(value) if value is not None else '-'}")


if __name__ == "__main__":
    main()
