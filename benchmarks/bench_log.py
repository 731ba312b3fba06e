"""Cost of the MCAP run log per episode (target: <= 8 us/episode at 10^6 episodes, flat memory).

Feeds :class:`pathplan_cli.runlog.RunLog` with synthetic ``EpisodeBatch`` chunks of
realistic size (17-20 steps of integer lattice moves in a 200 x 200 world,
``max_steps`` 100, slowly drifting weights, ~2 % timeouts, a few collisions),
1000 episodes per chunk as ``learn.run`` delivers them, and reports:

* wall us/episode from the first ``write`` to the end of ``close`` (the whole log);
* CPU us/episode of the process (writer thread + the caller's copies);
* us/episode spent inside ``write`` by the caller (what the learning loop pays);
* bytes/episode on disk, and resident memory along the way (flat = bounded);
* optionally (``--read``) the cost of ``read_log`` (wall and CPU), with the bulk NumPy
  decode of the ``/episode`` scalars and with plain protobuf decoding of every message.

Run: ``.venv/bin/python benchmarks/bench_log.py [--episodes 1000000] [--read]``.
The machine's load average is printed: the numbers are only comparable at equal load.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from pathplan_cli.config import load_experiment, load_world
from pathplan_cli.core.records import EpisodeBatch
from pathplan_cli.runlog import RunLog, decode, log_files, read_log


def synthetic_chunk(n: int, max_steps: int, rng: np.random.Generator) -> EpisodeBatch:
    """``n`` plausible episodes: 17-20 lattice steps from (20, 20) towards (180, 180)."""
    b = EpisodeBatch.empty(n, max_steps)
    b.n = n
    steps = rng.integers(17, 21, n)
    b.steps[:] = steps
    v = np.clip(np.rint(rng.normal(8.5, 2.5, (n, max_steps, 2))), -15, 15)
    mask = np.arange(max_steps)[None, :] < steps[:, None]
    v *= mask[..., None]
    b.velocities[:] = v
    b.positions[:, 0] = (20.0, 20.0)
    b.positions[:, 1:] = 20.0 + np.cumsum(v, axis=1)
    b.positions[:, 1:] *= mask[..., None]
    b.collided[:] = (rng.random((n, max_steps)) < 0.01) & mask
    b.arrived[:] = rng.random(n) > 0.02
    b.min_clearance[:] = rng.random(n) * 15
    b.R_time[:] = np.where(b.arrived[:n], 10.0, 0.0)
    b.R_dist[:] = b.min_clearance[:n] / 15 * 10
    b.R[:] = 0.5 * (b.R_time[:n] + b.R_dist[:n])
    drift = np.cumsum(rng.normal(0, 1e-4, (n, 3)), axis=0)
    b.b_before[:] = 1.0 + drift
    b.b_after[:] = b.b_before[:n] + rng.normal(0, 1e-5, (n, 3))
    b.eligibility[:] = rng.normal(0, 3, (n, 3))
    return b


def rss_mb() -> float:
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    return float("nan")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=1_000_000)
    ap.add_argument("--chunk", type=int, default=1000)
    ap.add_argument("--path-every", type=int, default=1000)
    ap.add_argument("--dir", type=Path, default=None, help="run directory (default: a temporary one, removed)")
    ap.add_argument("--read", action="store_true", help="also time read_log on the result")
    args = ap.parse_args()

    world, exp = load_world("fig1"), load_experiment("paper")
    rng = np.random.default_rng(0)
    pool = [synthetic_chunk(args.chunk, world.max_steps, rng) for _ in range(8)]
    tmp = tempfile.TemporaryDirectory() if args.dir is None else None
    run_dir = Path(tmp.name) / "run" if tmp else args.dir

    print(f"load average before: {os.getloadavg()}, cpus: {os.cpu_count()}")
    rss0 = rss_mb()
    samples = []
    in_write = 0.0
    t0, c0 = time.perf_counter(), time.process_time()
    with RunLog(run_dir, world, exp, path_every=args.path_every) as log:
        done = 0
        while done < args.episodes:
            b = pool[(done // args.chunk) % len(pool)]
            b.n = min(args.chunk, args.episodes - done)
            b.index[: b.n] = np.arange(done, done + b.n)
            tw = time.perf_counter()
            log.write(b)
            in_write += time.perf_counter() - tw
            done += b.n
            if done % max(args.chunk, args.episodes // 10) == 0:
                samples.append((done, rss_mb()))
        tc = time.perf_counter()
    t1, c1 = time.perf_counter(), time.process_time()
    n = args.episodes
    size = sum(f.stat().st_size for f in log_files(run_dir))
    print(f"episodes: {n:,} in chunks of {args.chunk}, /path every {args.path_every}")
    print(f"wall: {(t1 - t0) / n * 1e6:.2f} us/episode (close: {(t1 - tc) * 1e3:.0f} ms)")
    print(f"cpu:  {(c1 - c0) / n * 1e6:.2f} us/episode (process, both threads)")
    print(f"in write(): {in_write / n * 1e6:.2f} us/episode (caller: copy + queue, incl. waits on a full queue)")
    print(f"disk: {size / n:.0f} B/episode, {size / 2**20:.1f} MiB")
    print(f"rss MiB: start {rss0:.0f}; " + ", ".join(f"{k:,}: {m:.0f}" for k, m in samples))
    print(f"load average after: {os.getloadavg()}")
    if args.read:
        bulk = decode.rows_in

        def protobuf(data, starts, ends, fid):
            return decode.rows_protobuf([data[a:b] for a, b in zip(starts.tolist(), ends.tolist())], fid)

        for name, rows in (("bulk head decode", bulk), ("protobuf per message", protobuf)):
            decode.rows_in = rows  # what the reader calls for each chunk's /episode messages
            t, c = time.perf_counter(), time.process_time()
            data = read_log(run_dir)
            dt, dc = time.perf_counter() - t, time.process_time() - c
            print(f"read_log, {name}: {dt:.2f} s wall, {dc:.2f} s CPU ({len(data):,} episodes, notes {data.notes})")
        decode.rows_in = bulk
    if tmp:
        tmp.cleanup()


if __name__ == "__main__":
    main()
