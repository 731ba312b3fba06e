"""What ``learn --live`` costs: the CPU time of one ``LiveServer.publish`` (four messages) without a client.

    .venv/bin/python benchmarks/bench_live.py

At most ``RATE_HZ`` publishes happen per second whatever the episode rate, so the
cost per second of learning is this figure times ``RATE_HZ``.
"""

from __future__ import annotations

import resource
import time

from pathplan_cli.config import Experiment, load_world
from pathplan_cli.core.objective import Scene
from pathplan_cli.fast import make_runner
from pathplan_cli.learn.reinforce import LearnerState, run
from pathplan_cli.runlog.live import RATE_HZ, LiveServer


def cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)  # every thread of the process, the SDK's included
    return r.ru_utime + r.ru_stime


def main(calls: int = 500) -> None:
    world, exp = load_world("fig1"), Experiment()
    scene = Scene.build(world, exp)
    state = LearnerState.start(exp)
    chunks = []
    run(scene, exp, state, 1000, runner=make_runner(scene), on_chunk=lambda b, s: chunks.append(b.copy()))
    server = LiveServer(world, port=0)
    try:
        c0, t0 = cpu(), time.perf_counter()
        for _ in range(calls):
            server.last = -1e9  # defeat the rate limit: time the publish itself
            server.publish(chunks[0], state, 10**6, 5.0)
        c1, t1 = cpu(), time.perf_counter()
    finally:
        server.stop()
    per = (c1 - c0) / calls
    print(f"publish: {per * 1e3:.3f} ms CPU, {(t1 - t0) / calls * 1e3:.3f} ms wall per call")
    print(f"at {RATE_HZ:g} publishes/s: {per * RATE_HZ * 100:.2f} % of one core")


if __name__ == "__main__":
    main()
