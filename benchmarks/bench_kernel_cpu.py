"""CPU time of the compiled learning loop alone, a base tree against this one: ``python benchmarks/bench_kernel_cpu.py``.

One process (``--once``) builds the runner for a world, warms it up (compile
or cache load excluded), then times ``--repeats`` chunks of ``--episodes``
learning episodes from the experiment's initial state (the same work each
time) on this thread's CPU time, and prints the least, as ns per candidate
per robot step (CPU time / (robot steps * K); a team world runs as a team).

The default driver alternates such processes between this tree and, with
``--base DIR``, the ``pathplan_cli`` package of another tree (put first on
``PYTHONPATH``), ``--processes`` of each, and reports each one's median and min
over its processes: the machine is shared, so only alternating processes
compare fairly. Example::

    mkdir /tmp/base && git archive 5c5d35a | tar -x -C /tmp/base
    .venv/bin/python benchmarks/bench_kernel_cpu.py --base /tmp/base --processes 7
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def once(world: str, experiment: str, episodes: int, repeats: int) -> dict:
    """Time one process's repeats; the least CPU time per robot-candidate-step, and every repeat's.
    A team world plans as a team (with ``experiments/team.yaml`` if ``experiment`` is not given)."""
    from pathplan_cli import config, fast
    from pathplan_cli.core.team import build_scene
    from pathplan_cli.learn.reinforce import LearnerState

    w = config.load_world(world)
    exp = config.load_experiment(experiment or str(ROOT / "experiments" / ("team.yaml" if w.robots else "paper.yaml")))
    scene = build_scene(w, exp)
    robots = len(w.team)
    K = len(scene.candidates)
    runner = fast.make_runner(scene)
    warm = LearnerState.start(exp, robots)
    runner(scene, exp, warm, warm.rng.random((20, scene.draws)), scene.new_batch(20))
    out = scene.new_batch(episodes)
    cpu, steps = [], None
    for _ in range(repeats):
        state = LearnerState.start(exp, robots)
        uniforms = state.rng.random((episodes, scene.draws))
        c0 = time.thread_time()
        runner(scene, exp, state, uniforms, out)
        cpu.append(time.thread_time() - c0)
        steps = int(out.robot_steps[: out.n].sum())
    per = [c / (steps * K) * 1e9 for c in cpu]
    return {"K": K, "steps": steps, "ns": min(per), "all_ns": per}


def drive(args: argparse.Namespace) -> None:
    """Alternate ``--once`` processes between the trees; print medians and mins."""
    trees = {"base": str(args.base)} if args.base else {}
    trees["this tree"] = str(ROOT)
    results: dict[str, list[float]] = {t: [] for t in trees}
    for i in range(args.processes):
        for label, path in trees.items():
            env = dict(os.environ)
            env["PYTHONPATH"] = os.pathsep.join(filter(None, [path, env.get("PYTHONPATH")]))
            cmd = [sys.executable, __file__, "--once", "--world", args.world, "--experiment", args.experiment or ""]
            cmd += ["--episodes", str(args.episodes), "--repeats", str(args.repeats)]
            r = json.loads(subprocess.run(cmd, env=env, check=True, capture_output=True, text=True).stdout)
            results[label].append(r["ns"])
            print(f"{i + 1:>3} {label:<10} {r['ns']:.3f} ns  (steps {r['steps']}, K {r['K']})", flush=True)
    print(f"\n{'tree':<10} {'median':>8} {'min':>8}   ns CPU per candidate-step, {args.processes} processes")
    for label, v in results.items():
        print(f"{label:<10} {statistics.median(v):8.3f} {min(v):8.3f}")
    if len(trees) == 2:
        a, b = (statistics.median(v) for v in results.values())
        print(f"this tree / base (medians): {b / a:.4f}")
    print(f"load average at the end: {os.getloadavg()[0]:.2f}")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", type=Path, help="a tree whose pathplan_cli is timed beside this one's")
    ap.add_argument("--world", default=str(ROOT / "worlds" / "fig1.yaml"))
    ap.add_argument("--experiment", help="default: experiments/paper.yaml, a team's experiments/team.yaml")
    ap.add_argument("--episodes", type=int, default=5000, help="episodes per repeat (default 5000)")
    ap.add_argument("--repeats", type=int, default=13, help="repeats per process; the least counts (default 13)")
    ap.add_argument("--processes", type=int, default=5, help="processes per tree, alternating (default 5)")
    ap.add_argument("--once", action="store_true", help="time one process and print its JSON")
    args = ap.parse_args(argv)
    if args.once:
        print(json.dumps(once(args.world, args.experiment, args.episodes, args.repeats)))
    else:
        drive(args)


if __name__ == "__main__":
    main()
