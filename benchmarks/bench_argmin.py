"""Deterministic (argmin) paths: the compiled rollout against the NumPy reference, and against
stochastic episodes: ``python benchmarks/bench_argmin.py [WORLD] --paths 65 --episodes 1000``.

Times, on this process's CPU clock, ``--paths`` argmin paths at the search's probe weights
(``ChunkRunner.deterministic``, one call; compile or cache load excluded) and the same paths by
``learn.evaluate.deterministic`` (NumPy), then ``--episodes`` stochastic episodes at b0 through the
compiled learning loop, alternating the three ``--repeats`` times; prints each one's median.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

from pathplan_cli import config, fast
from pathplan_cli.core.objective import Scene
from pathplan_cli.learn import evaluate

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("world", nargs="?", default=str(ROOT / "worlds" / "fig1.yaml"))
    ap.add_argument("--experiment", default=str(ROOT / "experiments" / "paper.yaml"))
    ap.add_argument("--paths", type=int, default=65)
    ap.add_argument("--episodes", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args()
    exp = config.load_experiment(a.experiment)
    scene = Scene.build(config.load_world(a.world), exp)
    rn = fast.make_runner(scene)
    W = np.random.default_rng(0).uniform([0.8, 0.05, 1.0], [1.7, 0.8, 3.0], size=(a.paths, 3))
    W[0] = 1.0
    rn.deterministic(exp, W[:2])  # compile or load the cache
    evaluate.episodes_at(scene, exp, W[0], 10, 0, rn)
    t = {"compiled argmin": [], "NumPy argmin": [], "compiled stochastic": []}
    steps = {}
    for _ in range(a.repeats):
        c = time.process_time()
        b = rn.deterministic(exp, W)
        t["compiled argmin"].append(time.process_time() - c)
        steps["compiled argmin"] = int(b.steps[: b.n].sum())
        c = time.process_time()
        n = sum(evaluate.deterministic(scene, exp, w).steps for w in W)
        t["NumPy argmin"].append(time.process_time() - c)
        steps["NumPy argmin"] = n
        c = time.process_time()
        o = evaluate.episodes_at(scene, exp, W[0], a.episodes, 0, rn)
        t["compiled stochastic"].append(time.process_time() - c)
        steps["compiled stochastic"] = int(o["steps"].sum())
    K = len(scene.candidates)
    print(
        f"{Path(a.world).name}: K = {K}, {a.paths} argmin paths, {a.episodes} stochastic episodes, {a.repeats} repeats"
    )
    for k, v in t.items():
        m = statistics.median(v)
        print(
            f"{k:>20}: {m * 1e3:9.2f} ms  {steps[k]:7d} steps  {m / steps[k] * 1e6:8.2f} us/step  {m / steps[k] / K * 1e9:7.2f} ns/candidate-step"
        )


if __name__ == "__main__":
    main()
