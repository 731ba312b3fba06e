"""Speed of the compiled team loop for R = 1, 2, 4, 8 robots: ``python benchmarks/bench_team.py``.

The world (written to a temporary directory): an arena of 100 x 100 with a disc
in the middle, R robots of radius 1 on a circle of radius 40, each going to the
far side (antipodal, turned by half the robots' spacing so that no goal lies on a
start), candidates with v_max = 15 (K = 709, as fig1's), max_steps 60. R >= 2 run
``experiments/team.yaml`` (with the repulsion term); R = 1 runs it without
interaction terms, so that it does the one-robot kernel's work, and is compared
with the one-robot kernel (``pathplan_cli.fast.make_runner``) on the same robot
written in the classic format, from the package found on ``--base`` (e.g. the
commit this branch started from, ``git archive 73b4e57 | tar -x -C /tmp/base``)
or this one.

One process (``--once``) builds the runner, warms it up (compile or cache load
excluded), times ``--repeats`` chunks of ``--episodes`` learning episodes from the
initial state on its thread's CPU time and prints the least: episodes per CPU
second and ns per robot-candidate-step (CPU time / (sum of the robots' steps * K)).
The driver alternates the processes (classic, team R = 1, then R = 2, 4, 8),
``--processes`` of each, and prints each one's median: the machine is shared, so
only alternating processes compare fairly.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent


def world_doc(R: int) -> dict:
    robots = []
    for i in range(R):
        a = 2 * math.pi * i / R + math.pi / 4
        g = a + math.pi + (math.pi / R if R > 1 else 0.0)
        start = [round(2 * (50 + 40 * math.cos(a))) / 2, round(2 * (50 + 40 * math.sin(a))) / 2]
        goal = [round(2 * (50 + 40 * math.cos(g))) / 2, round(2 * (50 + 40 * math.sin(g))) / 2]
        robots.append({"name": f"r{i}", "start": start, "goal": goal, "goal_radius": 3, "robot_radius": 1})
    return {
        "name": f"bench_circle_{R}",
        "arena": {"width": 100, "height": 100},
        "candidates": {"v_max": 15, "step": 1},
        "max_steps": 60,
        "obstacles": [{"type": "circle", "center": [50, 50], "radius": 8}],
        "robots": robots,
    }


def classic_doc() -> dict:
    d = world_doc(1)
    r = d.pop("robots")[0]
    r.pop("name")
    return {**d, **r, "name": "bench_circle_classic"}


def once(mode: str, R: int, episodes: int, repeats: int, tmp: Path) -> dict:
    import numpy as np

    from pathplan_cli.config import Experiment, load_world, parse
    from pathplan_cli.learn.reinforce import LearnerState

    data = yaml.safe_load((ROOT / "experiments" / "team.yaml").read_text())
    if mode != "team" or R == 1:  # one robot: no interaction terms (the one-robot kernel's work),
        data["objective"].pop("interaction", None)  # and a file the base package can read
        data["reward"].pop("team", None)
    exp = parse(Experiment, data, "experiments/team.yaml")
    path = tmp / f"{mode}_{R}.yaml"
    path.write_text(yaml.safe_dump(classic_doc() if mode == "classic" else world_doc(R)))
    world = load_world(path)
    if mode == "classic":
        from pathplan_cli.core.objective import Scene
        from pathplan_cli.fast import make_runner

        scene = Scene.build(world, exp)
        runner = make_runner(scene)
        K = len(scene.candidates)
        steps_of = lambda batch: int(batch.steps[: batch.n].sum())  # noqa: E731
    else:
        from pathplan_cli.core.team import TeamScene
        from pathplan_cli.fast import make_runner

        scene = TeamScene.build(world, exp)
        runner = make_runner(scene)
        K = len(scene.candidates)
        steps_of = lambda batch: int(batch.robot_steps[: batch.n].sum())  # noqa: E731
    buf = scene.new_batch(episodes) if hasattr(scene, "new_batch") else None
    if buf is None:
        from pathplan_cli.core.records import EpisodeBatch

        buf = EpisodeBatch.empty(episodes, scene.max_steps)
    draws = getattr(scene, "draws", scene.max_steps)
    u = np.random.default_rng(0).random((episodes, draws))
    runner(scene, exp, LearnerState.start(exp), u[:10], buf)  # warm-up: compile or load the cache
    best = None
    for _ in range(repeats):
        st = LearnerState.start(exp)
        t0 = time.thread_time()
        runner(scene, exp, st, u, buf)
        cpu = time.thread_time() - t0
        steps = steps_of(buf)
        if best is None or cpu < best[0]:
            best = (cpu, steps)
    cpu, steps = best
    return {"mode": mode, "R": R, "K": K, "episodes_per_s": episodes / cpu, "ns_per_robot_candidate_step": cpu / (steps * K) * 1e9,
            "robot_steps_per_episode": steps / episodes}  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--once", nargs=2, metavar=("MODE", "R"), help="one measurement: classic|team and R")
    ap.add_argument("--episodes", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--processes", type=int, default=5)
    ap.add_argument("--base", type=Path, help="the package to time the one-robot kernel from (default: this one)")
    a = ap.parse_args()
    if a.once:
        with tempfile.TemporaryDirectory() as tmp:
            print(json.dumps(once(a.once[0], int(a.once[1]), a.episodes, a.repeats, Path(tmp))))
        return
    runs: dict[str, list[dict]] = {}
    plan = [("classic", 1), ("team", 1)]
    for p in range(a.processes):
        for mode, R in plan + ([("team", 2), ("team", 4), ("team", 8)] if p < a.processes else []):
            env = dict(os.environ)
            if mode == "classic" and a.base is not None:
                env["PYTHONPATH"] = str(a.base)
            cmd = [sys.executable, __file__, "--once", mode, str(R), "--episodes", str(a.episodes // (R if R > 2 else 1)),
                   "--repeats", str(a.repeats)]  # fmt: skip
            res = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=str(a.base or ROOT), check=True)
            r = json.loads(res.stdout.strip().splitlines()[-1])
            runs.setdefault(f"{mode} R={R}", []).append(r)
            print(
                f"  {mode} R={R}: {r['ns_per_robot_candidate_step']:.2f} ns, {r['episodes_per_s']:,.0f} ep/s",
                flush=True,
            )
    print(f"\n{a.processes} alternating processes each, load average {os.getloadavg()[0]:.2f} at the end")
    print("| loop | robots R | episodes per CPU s | ns per robot-candidate-step | robot steps per episode |")
    print("| --- | --- | --- | --- | --- |")
    for name, rs in runs.items():
        ns = [r["ns_per_robot_candidate_step"] for r in rs]
        eps = [r["episodes_per_s"] for r in rs]
        label = "one-robot kernel (classic world)" if name.startswith("classic") else "team kernel"
        print(f"| {label} | {rs[0]['R']} | {statistics.median(eps):,.0f} | {statistics.median(ns):.2f} "
              f"(min {min(ns):.2f}, max {max(ns):.2f}) | {rs[0]['robot_steps_per_episode']:.1f} |")  # fmt: skip


if __name__ == "__main__":
    main()
