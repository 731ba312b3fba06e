"""Speed of the compiled team loop for R = 1, 2, 4, 8 robots: ``python benchmarks/bench_team.py``.

The world (written to a temporary directory): an arena of 100 x 100 with a disc
in the middle, R robots of radius 1 on a circle of radius 40, each going to the
far side (antipodal, turned by half the robots' spacing so that no goal lies on a
start), candidates with v_max = 15 (K = 709, as fig1's), max_steps 60. R >= 2 run
``experiments/team.yaml`` (with the repulsion term); R = 1 runs it without
interaction terms, so that it does the one-robot kernel's work, and is compared
as a one-robot world. With ``--base DIR`` (another tree, e.g. ``mkdir /tmp/base &&
git archive 5c5d35a | tar -x -C /tmp/base``), every case runs in that tree's ``pathplan_cli``
too (first on ``PYTHONPATH``), alternating with this tree's, side by side.

One process (``--once``) builds the runner, warms it up (compile or cache load
excluded), times ``--repeats`` chunks of ``--episodes`` learning episodes from the
initial state on its thread's CPU time and prints the least: episodes per CPU
second and ns per robot-candidate-step (CPU time / (sum of the robots' steps * K)).
The driver alternates the processes (one robot, then R = 2, 4, 8; old then new),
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


def once(tree: str, mode: str, R: int, episodes: int, repeats: int, tmp: Path) -> dict:
    """One process, timing the ``pathplan_cli`` first on the path (``tree`` is its label)."""
    import numpy as np

    from pathplan_cli import config as cfg
    from pathplan_cli import fast
    from pathplan_cli.core.objective import Scene
    from pathplan_cli.core.team import TeamScene
    from pathplan_cli.learn.reinforce import LearnerState

    data = yaml.safe_load((ROOT / "experiments" / "team.yaml").read_text())
    if mode != "team" or R == 1:  # one robot: no interaction terms (the one-robot kernel's work)
        data["objective"].pop("interaction", None)
        data["reward"].pop("team", None)
    exp = cfg.parse(cfg.Experiment, data, "experiments/team.yaml")
    path = tmp / f"{mode}_{R}.yaml"
    path.write_text(yaml.safe_dump(classic_doc() if mode == "classic" else world_doc(R)))
    world = cfg.load_world(path)
    scene = Scene.build(world, exp) if mode == "classic" else TeamScene.build(world, exp)
    runner = fast.make_runner(scene)
    K = len(scene.candidates)
    buf = scene.new_batch(episodes)
    u = np.random.default_rng(0).random((episodes, scene.draws))
    runner(scene, exp, LearnerState.start(exp), u[:10], buf)  # warm-up: compile or load the cache
    best = None
    for _ in range(repeats):
        st = LearnerState.start(exp)
        t0 = time.thread_time()
        runner(scene, exp, st, u, buf)
        cpu = time.thread_time() - t0
        steps = int(buf.robot_steps[: buf.n].sum()) if mode == "team" else int(buf.steps[: buf.n].sum())
        if best is None or cpu < best[0]:
            best = (cpu, steps)
    cpu, steps = best
    return {"package": tree, "mode": mode, "R": R, "K": K, "episodes_per_s": episodes / cpu,
            "ns_per_robot_candidate_step": cpu / (steps * K) * 1e9, "robot_steps_per_episode": steps / episodes}  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--once", nargs=3, metavar=("TREE", "MODE", "R"), help="one measurement")
    ap.add_argument("--episodes", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--processes", type=int, default=5)
    ap.add_argument("--base", type=Path, help="another tree, to time its pathplan_cli beside this one's")
    a = ap.parse_args()
    if a.once:
        with tempfile.TemporaryDirectory() as tmp:
            print(json.dumps(once(a.once[0], a.once[1], int(a.once[2]), a.episodes, a.repeats, Path(tmp))))
        return
    trees = {"base": str(a.base)} if a.base is not None else {}
    trees["this tree"] = str(ROOT)
    runs: dict[str, list[dict]] = {}
    plan = [("classic", 1), ("team", 2), ("team", 4), ("team", 8)]
    for _ in range(a.processes):
        for mode, R in plan:
            for package, path in trees.items():  # side by side: base, then this tree, for every case
                env = dict(os.environ)
                env["PYTHONPATH"] = os.pathsep.join(filter(None, [path, env.get("PYTHONPATH")]))
                cmd = [sys.executable, __file__, "--once", package, mode, str(R), "--episodes",
                       str(a.episodes // (R if R > 2 else 1)), "--repeats", str(a.repeats)]  # fmt: skip
                res = subprocess.run(cmd, capture_output=True, text=True, env=env, check=True)
                r = json.loads(res.stdout.strip().splitlines()[-1])
                runs.setdefault(f"{package} {mode} R={R}", []).append(r)
                print(f"  {package} {mode} R={R}: {r['ns_per_robot_candidate_step']:.2f} ns", flush=True)
    print(f"\n{a.processes} alternating processes each, load average {os.getloadavg()[0]:.2f} at the end")
    print("| tree | loop | robots R | episodes per CPU s | ns per robot-candidate-step | robot steps per episode |")
    print("| --- | --- | --- | --- | --- | --- |")
    for rs in runs.values():
        ns = [r["ns_per_robot_candidate_step"] for r in rs]
        eps = [r["episodes_per_s"] for r in rs]
        loop = "one robot (classic world)" if rs[0]["mode"] == "classic" else "team"
        print(f"| {rs[0]['package']} | {loop} | {rs[0]['R']} | {statistics.median(eps):,.0f} | "
              f"{statistics.median(ns):.2f} (min {min(ns):.2f}, max {max(ns):.2f}) | {rs[0]['robot_steps_per_episode']:.1f} |")  # fmt: skip


if __name__ == "__main__":
    main()
