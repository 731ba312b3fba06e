"""Write docs/suite-results.md and docs/suite-gain.png from a finished suite sweep.

.venv/bin/pathplan sweep experiments/sweeps/suite.yaml --out runs/suite
.venv/bin/python scripts/suite_results.py runs/suite
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from pathplan_cli.analysis.suite_report import figure, markdown, per_world  # noqa: E402

HEAD = """# Learning on the generated suite: does the paper's method generalise?

`experiments/sweeps/suite.yaml` learns with the paper's rule and constants on
every world of `worlds/suite/` (50 worlds made by `pathplan worlds generate`,
see [world-suite.md](world-suite.md)), seeds 0, 1 and 2, {episodes} episodes
per run. For each run, `R_before` is the mean R of the stochastic policy at the
initial weights b = (1, 1, 1) over 10,000 episodes without learning, and
`R_last` the mean of the last 10,000 learning episodes; the gain is their
difference, averaged over the seeds of a world.

Made by:

    .venv/bin/pathplan sweep experiments/sweeps/suite.yaml --out runs/suite --workers 2
    .venv/bin/python scripts/suite_results.py runs/suite

{machine}

![gain per world](suite-gain.png)

"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sweep", type=Path, help="the sweep's output directory (holds summary.csv)")
    ap.add_argument("--index", type=Path, default=Path("worlds/suite/index.csv"))
    ap.add_argument("--docs", type=Path, default=Path("docs"))
    ap.add_argument("--episodes", default="10^5")
    ap.add_argument("--machine", default="")
    a = ap.parse_args()
    rows = per_world(a.sweep / "summary.csv", a.index)
    figure(rows, a.docs / "suite-gain.png")
    text = HEAD.format(episodes=a.episodes, machine=a.machine) + markdown(rows)
    (a.docs / "suite-results.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
