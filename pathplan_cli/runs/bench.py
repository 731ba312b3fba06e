"""Throughput of the compiled learning loop (:func:`pathplan_cli.fast.loop.episodes`).

:func:`bench_learn` warms the kernel up (compile or cache load excluded), then
times ``repeats`` chunks of ``episodes`` learning episodes, each from the
experiment's initial state, and reports the best repeat (least disturbed by
other load) and the median. :func:`bench_pipeline` times a whole learning run
(loop, MCAP log, checkpoints) in a temporary run directory. No printing: the
CLI and ``benchmarks/`` format the numbers.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

import numpy as np

from pathplan_cli.config import Experiment, World
from pathplan_cli.core.records import EpisodeBatch
from pathplan_cli.core.team import build_scene
from pathplan_cli.learn.reinforce import LearnerState
from pathplan_cli.learn.runner import runner_for


def robot_steps(batch: EpisodeBatch) -> int:
    """Steps the robots took in ``batch``, summed over robots (one robot: the episodes' steps)."""
    return int(batch.robot_steps[: batch.n].sum())  # a robot alone: a view of its steps


def bench_learn(world: World, experiment: Experiment, episodes: int, repeats: int) -> dict:
    """Time the compiled chunk runner on ``episodes`` episodes, ``repeats`` times (a team's too: the
    episodes are those of ``learn``'s first chunk, every robot planning).

    Returns a JSON-ready dict: ``episodes_per_s``, ``us_per_step`` (per robot step),
    ``ns_per_candidate_step`` (per robot-candidate-step; best repeat), ``median_episodes_per_s``,
    ``robots``, ``mean_steps`` per episode (a team's: its length, the last robot's arrival or the
    step limit), ``mean_robot_steps`` per episode (summed over robots), ``steps`` and ``robot_steps``
    (totals of the best repeat), ``K`` candidates, ``projected_s_1e6`` (seconds
    for 10^6 episodes at the best rate), ``cpu_ns_per_candidate_step`` (the
    same on this thread's CPU time: what the kernel costs when other processes
    share the cores), ``table_cells``, ``compile_s`` (first
    call, including a cache load), ``episodes``, ``repeats``, ``load_avg``
    (1-minute load average at the start, ``None`` where unavailable), ``runner_note``
    (why the NumPy reference loop was timed instead of the compiled one, else ``None``).
    """
    if episodes <= 0 or repeats <= 0:
        raise ValueError("episodes and repeats must be positive")
    scene = build_scene(world, experiment)
    robots = len(world.team)
    K = len(scene.candidates)
    t0 = time.perf_counter()
    runner, why = runner_for(scene, experiment)  # a world learn accepts, bench times the same way
    tabulate_s = time.perf_counter() - t0
    out = scene.new_batch(episodes)

    t0 = time.perf_counter()
    _warm_up(scene, experiment, runner, robots)
    compile_s = time.perf_counter() - t0

    try:
        load = os.getloadavg()[0]
    except OSError:
        load = None
    times, cpu, steps, moves = [], [], [], []
    for _ in range(repeats):
        state = LearnerState.start(experiment, robots)
        uniforms = state.rng.random((episodes, scene.draws))
        t0, c0 = time.perf_counter(), time.thread_time()
        runner(scene, experiment, state, uniforms, out)
        times.append(time.perf_counter() - t0)
        cpu.append(time.thread_time() - c0)
        steps.append(int(out.steps[: out.n].sum()))
        moves.append(robot_steps(out))
    best = int(np.argmin(times))
    dt, n_steps = times[best], max(moves[best], 1)  # per robot step: for one robot, per step
    return {
        "world": world.name,
        "experiment": experiment.name,
        "episodes": episodes,
        "repeats": repeats,
        "robots": robots,
        "K": K,
        "steps": steps[best],
        "robot_steps": moves[best],
        "mean_steps": steps[best] / episodes,
        "mean_robot_steps": moves[best] / episodes,
        "episodes_per_s": episodes / dt,
        "median_episodes_per_s": episodes / float(np.median(times)),
        "us_per_step": dt / n_steps * 1e6,
        "ns_per_candidate_step": dt / (n_steps * K) * 1e9,
        "projected_s_1e6": dt / episodes * 1e6,
        "cpu_ns_per_candidate_step": min(cpu) / (n_steps * K) * 1e9,
        "table_cells": getattr(runner, "table_cells", 0),
        "tabulate_s": tabulate_s,
        "compile_s": compile_s,
        "load_avg": load,
        "runner_note": why,
    }


def bench_pipeline(world: World, experiment: Experiment, episodes: int) -> dict:
    """Time :func:`pathplan_cli.runs.training.train` for ``episodes`` episodes in a temporary
    run directory (compile excluded: the kernel is warmed up first).

    Returns ``episodes``, ``wall_s``, ``episodes_per_s``, ``projected_s_1e6``,
    ``bytes_per_episode`` (MCAP log size / episodes), and what the run's log holds:
    ``log_episodes`` and ``log_steps`` (the episodes' steps summed; a team's: its episodes' lengths).
    """
    from pathplan_cli import config
    from pathplan_cli.runlog import log_files, read_log
    from pathplan_cli.runs import training

    if episodes <= 0:
        raise ValueError("episodes must be positive")
    exp = config.with_overrides(experiment, episodes=episodes)
    scene = build_scene(world, exp)
    _warm_up(scene, exp, runner_for(scene, exp)[0], len(world.team))
    with tempfile.TemporaryDirectory(prefix="pathplan-bench-") as tmp:
        run_dir = training.create_run(world, exp, out_dir=Path(tmp) / "run")
        summary = training.train(run_dir)
        size = sum(f.stat().st_size for f in log_files(run_dir))
        log = read_log(run_dir)
    wall = max(summary.wall_seconds, 1e-9)
    n = summary.new_episodes
    return {
        "episodes": n,
        "log_episodes": len(log),
        "log_steps": int(log.steps.sum()),
        "wall_s": wall,
        "episodes_per_s": n / wall,
        "projected_s_1e6": wall / max(n, 1) * 1e6,
        "bytes_per_episode": size / max(n, 1),
    }


def _warm_up(scene, experiment: Experiment, runner, robots: int) -> None:
    """One episode through ``runner``: the kernel compiled or loaded from its cache before timing."""
    warm = LearnerState.start(experiment, robots)
    runner(scene, experiment, warm, warm.rng.random((1, scene.draws)), scene.new_batch(1))
