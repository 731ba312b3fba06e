"""CPU time of the compiled learning loop alone, old package against new: ``python benchmarks/bench_kernel_cpu.py``.

One process (``--once``) builds the runner for a world, warms it up (compile
or cache load excluded), then times ``--repeats`` chunks of ``--episodes``
learning episodes from the experiment's initial state (the same work each
time) on this thread's CPU time, and prints the least, as ns per candidate
per step (CPU time / (steps * K)).

The default driver alternates such processes between the packages named by
``--package`` (``pathplan_cli``: this tree; ``pathplan``: a tree from before the
package was renamed, found on ``--old-path``), ``--processes``
of each, and reports each package's median and min over its processes: the
machine is shared, so only alternating processes compare fairly. Example::

    mkdir /tmp/old && git archive cf4c567 | tar -x -C /tmp/old
    .venv/bin/python benchmarks/bench_kernel_cpu.py --package pathplan --package pathplan_cli \\
        --old-path /tmp/old --processes 7
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _modules(package: str) -> dict:
    """The few names the benchmark needs, from this tree (``pathplan_cli``) or a tree before the
    package was renamed (``pathplan``, the same layout)."""
    if package not in ("pathplan_cli", "pathplan"):
        raise SystemExit(f"unknown package {package!r} (pathplan_cli or pathplan)")
    names = {
        "config": "config",
        "objective": "core.objective",
        "records": "core.records",
        "learn": "learn.reinforce",
        "fast": "fast",
    }
    return {k: importlib.import_module(f"{package}.{v}") for k, v in names.items()}


def once(package: str, world: str, experiment: str, episodes: int, repeats: int) -> dict:
    """Time one process's repeats; the least CPU time per candidate-step, and every repeat's."""
    m = _modules(package)
    w = m["config"].load_world(world)
    exp = m["config"].load_experiment(experiment)
    scene = m["objective"].Scene.build(w, exp)
    K = len(scene.candidates)
    runner = m["fast"].make_runner(scene, exp)
    LearnerState, EpisodeBatch = m["learn"].LearnerState, m["records"].EpisodeBatch
    warm = LearnerState.start(exp)
    runner(scene, exp, warm, warm.rng.random((20, scene.max_steps)), EpisodeBatch.empty(20, scene.max_steps))
    out = EpisodeBatch.empty(episodes, scene.max_steps)
    cpu, steps = [], None
    for _ in range(repeats):
        state = LearnerState.start(exp)
        uniforms = state.rng.random((episodes, scene.max_steps))
        c0 = time.thread_time()
        runner(scene, exp, state, uniforms, out)
        cpu.append(time.thread_time() - c0)
        steps = int(out.steps[: out.n].sum())
    per = [c / (steps * K) * 1e9 for c in cpu]
    return {"package": package, "K": K, "steps": steps, "ns": min(per), "all_ns": per}


def drive(args: argparse.Namespace) -> None:
    """Alternate ``--once`` processes between the packages; print medians and mins."""
    results: dict[str, list[float]] = {p: [] for p in args.package}
    for i in range(args.processes):
        for p in args.package:
            env = dict(os.environ)
            if p == "pathplan":
                env["PYTHONPATH"] = os.pathsep.join(filter(None, [args.old_path, env.get("PYTHONPATH")]))
            cmd = [sys.executable, __file__, "--once", "--package", p, "--world", args.world]
            cmd += ["--experiment", args.experiment, "--episodes", str(args.episodes), "--repeats", str(args.repeats)]
            r = json.loads(subprocess.run(cmd, env=env, check=True, capture_output=True, text=True).stdout)
            results[p].append(r["ns"])
            print(f"{i + 1:>3} {p:<13} {r['ns']:.3f} ns  (steps {r['steps']}, K {r['K']})", flush=True)
    print(f"\n{'package':<13} {'median':>8} {'min':>8}   ns CPU per candidate-step, {args.processes} processes")
    for p, v in results.items():
        print(f"{p:<13} {statistics.median(v):8.3f} {min(v):8.3f}")
    if len(args.package) == 2:
        a, b = (statistics.median(results[p]) for p in args.package)
        print(f"{args.package[1]} / {args.package[0]} (medians): {b / a:.4f}")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--package",
        action="append",
        help="pathplan_cli (this tree) or pathplan (an old tree on --old-path); repeatable",
    )
    ap.add_argument("--old-path", default="/tmp/old", help="folder holding the old pathplan package")
    ap.add_argument("--world", default=str(ROOT / "worlds" / "fig1.yaml"))
    ap.add_argument("--experiment", default=str(ROOT / "experiments" / "paper.yaml"))
    ap.add_argument("--episodes", type=int, default=5000, help="episodes per repeat (default 5000)")
    ap.add_argument("--repeats", type=int, default=13, help="repeats per process; the least counts (default 13)")
    ap.add_argument("--processes", type=int, default=5, help="processes per package, alternating (default 5)")
    ap.add_argument("--once", action="store_true", help="time one process and print its JSON")
    args = ap.parse_args(argv)
    args.package = args.package or ["pathplan_cli"]
    if args.once:
        print(json.dumps(once(args.package[0], args.world, args.experiment, args.episodes, args.repeats)))
    else:
        drive(args)


if __name__ == "__main__":
    main()
