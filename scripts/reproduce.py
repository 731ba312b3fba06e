"""Reproduce the paper's Sect. 4 and write the comparison into docs/ and the README.

    python scripts/reproduce.py --seeds 0 1 2            (what `make reproduce` runs)

One run of the paper's experiment per seed (10^6 episodes each unless
--episodes says otherwise) under --out, two at a time on this machine's
cores; an interrupted reproduction continues where it stopped when run again.
Then Figs. 3-6 (Fig. 3 with the mean +- sd band over seeds) go to --docs, the
table to docs/reproduction.md and between the README's reproduce markers.
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import sys
from pathlib import Path

import numpy as np

from pathplan_cli import config
from pathplan_cli.analysis import plots, report
from pathplan_cli.analysis.findings import PAPER
from pathplan_cli.errors import PathplanError
from pathplan_cli.runlog import read_log
from pathplan_cli.runs import reproduce


def machine() -> str:
    model = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{os.cpu_count()} cores, {model or platform.processor() or platform.machine()}, Python {platform.python_version()}"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--world", default="worlds/fig1.yaml")
    ap.add_argument("--experiment", default="experiments/paper.yaml")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--episodes", type=int, default=None, help="per seed (default: the experiment's)")
    ap.add_argument("--window", type=int, default=10_000)
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--out", type=Path, default=Path("runs/reproduce"))
    ap.add_argument("--docs", type=Path, default=Path("docs"))
    ap.add_argument("--readme", default="README.md", help="README to update ('' = none)")

    args = ap.parse_args()
    try:
        world = config.load_world(args.world)
        exp = config.load_experiment(args.experiment)
        print(f"reproducing on {world.name}: seeds {args.seeds}, runs under {args.out} ...", flush=True)
        results = reproduce.reproduce(
            world, exp, args.seeds, args.out, episodes=args.episodes, window=args.window, workers=args.workers
        )
        docs = args.docs
        docs.mkdir(parents=True, exist_ok=True)
        logs = [read_log(r.run_dir) for r in results]
        n = results[0].episodes
        before = float(np.mean([r.before["R"] for r in results]))
        marks = [
            (0, before, f"this project: R at b = (1,1,1), before learning ({before:.2f})"),
            (0, PAPER["R_before"], "paper: R before learning (4.35)"),
            (n, PAPER["R_after"], "paper: R at the end (8.17)"),
        ]
        plots.plot_rewards(logs, docs / "fig3_reward.png", args.window, marks=marks)
        early = max(n // 50, 10)
        plots.plot_rewards(logs, docs / "fig3b_reward_early.png", max(early // 40, 1), episodes=early, marks=marks[:2])
        plots.plot_weights(logs, docs / "fig4_weights.png")
        first = results[0]
        plots.plot_paths(logs[0], docs, first.initial, first.final, note=f"seed {first.seed}")
    except PathplanError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    workers = args.workers or min(len(args.seeds), os.cpu_count() or 1)
    text = report.table(results, machine=machine(), workers=workers)
    (docs / "reproduction.md").write_text(
        "# Reproduction of the paper's Sect. 4\n\n"
        f"Made by `python scripts/reproduce.py --seeds {' '.join(map(str, args.seeds))}`"
        f" ({results[0].episodes:,} episodes per seed, windows of {args.window:,}) on {machine()}.\n\n" + text
    )
    if args.readme:
        readme = Path(args.readme).read_text()
        block = f"<!-- reproduce:begin -->\n{text}<!-- reproduce:end -->"
        new, n = re.subn(r"<!-- reproduce:begin -->.*?<!-- reproduce:end -->", lambda m: block, readme, flags=re.S)
        if n:
            Path(args.readme).write_text(new)
    print(text)
    ok = all(all(r.criteria().values()) for r in results)
    print(
        "the four findings and Fig. 3's shape (a)-(e) met for every seed"
        if ok
        else "some criteria are not met (see the table)"
    )
    print(f"figures and table in {docs}/")
    return 0


if __name__ == "__main__":
    np.set_printoptions(precision=4)
    sys.exit(main())
