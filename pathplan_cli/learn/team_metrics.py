"""A team's metrics as multi-robot navigation reports them, for fixed weights.

Success (every robot arrives, no collision of any kind), the robot-robot and
robot-obstacle collision rates separately, makespan (the last arrival),
the sum of arrival times, the minimum distance between two robots' centres.
Episodes run through the same chunk runner as ``learn`` with ``epsilon = 0``
(as :func:`pathplan_cli.learn.evaluate.episodes_at`), so the randomness contract holds.
"""

from __future__ import annotations

import numpy as np

from pathplan_cli.config import Experiment
from pathplan_cli.core.records import EpisodeBatch, pairs
from pathplan_cli.core.team import TeamEpisode, TeamScene, team_rollout
from pathplan_cli.errors import PathplanError
from pathplan_cli.learn.evaluate import Moments, run_frozen
from pathplan_cli.learn.reinforce import ChunkRunner, reference_chunk


def checked_team_rollout(team: TeamScene, experiment: Experiment, weights, uniforms=None) -> TeamEpisode:
    """:func:`team_rollout`, refusing weights whose ``E_v`` overflows (as ``learn.evaluate.checked_rollout``)."""
    b = np.asarray(weights, float)
    with np.errstate(all="ignore"):  # overflow is reported below, in the user's terms
        ep = team_rollout(team, b, experiment.policy.temperature, experiment.reward, uniforms)
    if not all(np.isfinite(r.energy).all() and np.isfinite(r.prob).all() for r in ep.robots):
        shown = "; ".join("(" + ", ".join(f"{x:g}" for x in row) + ")" for row in np.atleast_2d(b))
        raise PathplanError(f"weights b = {shown}: E_v = b·E overflows float64 (--weights or objective.weights)")
    return ep


def _frozen_run(team: TeamScene, experiment: Experiment, weights, episodes: int, seed: int, runner, on_chunk) -> None:
    rows = np.array(team.rows(weights)).reshape(-1, team.n_terms)  # every weight row, as the runners take them
    run_frozen(team, experiment, rows, episodes, seed, runner, on_chunk)


def _rows(batch: EpisodeBatch) -> dict[str, np.ndarray]:
    n = batch.n
    arrived = batch.arrived[:n].copy()
    rows = {
        "R": batch.R[:n].copy(),
        "arrived": arrived,
        "rr": batch.pair_collided[:n].any(axis=(1, 2)),
        "ro": batch.robot_collided[:n].any(axis=(1, 2)),
        "makespan": np.where(arrived, batch.steps[:n], np.nan),
        "sum_arrival": np.where(arrived, batch.robot_steps[:n].sum(axis=1), np.nan),
        "min_distance": batch.min_robot_distance[:n].copy(),
        "max_distance": max_distance(batch),
        "robot_arrived": batch.robot_arrived[:n].copy(),
    }
    rows["success"] = arrived & ~rows["rr"] & ~rows["ro"]  # every robot arrived, no collision of any kind
    return rows


def team_episodes(
    team: TeamScene, experiment: Experiment, weights, episodes: int, seed: int, runner: ChunkRunner = reference_chunk
) -> dict[str, np.ndarray]:
    """One row per stochastic episode at fixed ``weights``: R, arrived (all), rr (a robot-robot
    collision), ro (a robot-obstacle collision), makespan, sum_arrival (NaN unless all
    arrived), min_distance, max_distance (:func:`max_distance`), robot_arrived (n, R), success."""
    chunks: list[dict[str, np.ndarray]] = []
    _frozen_run(team, experiment, weights, episodes, seed, runner, lambda batch, _s: chunks.append(_rows(batch)))
    return {k: np.concatenate([c[k] for c in chunks]) for k in chunks[0]}


def team_summary(
    team: TeamScene, experiment: Experiment, weights, episodes: int, seed: int, runner: ChunkRunner = reference_chunk
) -> dict:
    """:func:`team_stats` of :func:`team_episodes`, accumulated chunk by chunk (no row kept)."""
    m: dict[str, Moments] = {}

    def add(batch: EpisodeBatch, _state) -> None:
        for k, v in _rows(batch).items():
            m.setdefault(k, Moments()).add(v)

    _frozen_run(team, experiment, weights, episodes, seed, runner, add)
    return _stats(m)


def max_distance(batch: EpisodeBatch) -> np.ndarray:
    """``(n,)``: the farthest two robots' centres were apart at any time ``t <= steps`` (how well a
    team kept together); 0 for one robot."""
    n, S = batch.n, batch.max_steps
    P = batch.robot_positions[:n]
    out = np.zeros(n)
    live = np.arange(S + 1)[None, :] <= batch.steps[:n, None]
    for i, j in pairs(batch.robots):
        d = np.hypot(*(P[:, i] - P[:, j]).transpose(2, 0, 1))
        out = np.maximum(out, np.where(live, d, 0.0).max(axis=1))
    return out


def team_stats(rows: dict[str, np.ndarray]) -> dict:
    """The rates and means of :func:`team_episodes`' rows, JSON-ready."""
    m = {k: Moments() for k in rows}
    for k, v in rows.items():
        m[k].add(v)
    return _stats(m)


def _stats(m: dict[str, Moments]) -> dict:
    arrived = m["arrived"].mean > 0

    def mean_where(k: str):
        return m[k].mean if arrived else None

    return {
        "episodes": m["R"].n,
        "success_rate": m["success"].mean,
        "robot_robot_collision_rate": m["rr"].mean,
        "robot_obstacle_collision_rate": m["ro"].mean,
        "all_arrived_rate": m["arrived"].mean,
        "robot_arrival_rate": m["robot_arrived"].mean,
        "makespan": mean_where("makespan"),
        "sum_of_arrival_times": mean_where("sum_arrival"),
        "min_inter_robot_distance": m["min_distance"].mean,
        "max_inter_robot_distance": m["max_distance"].mean,
        "R": m["R"].mean,
    }


def describe_team(ep: TeamEpisode) -> dict:
    """The deterministic team path's outcome, JSON-ready."""
    return {
        "arrived": ep.arrived,
        "robot_arrived": [r.arrived for r in ep.robots],
        "makespan": ep.makespan,
        "sum_of_arrival_times": sum(r.arrival_time for r in ep.robots) if ep.arrived else None,
        "robot_robot_collisions": len(ep.pair_collisions),
        "robot_obstacle_collisions": sum(len(r.collision_steps) for r in ep.robots),
        "min_inter_robot_distance": ep.min_robot_distance,
        "R": ep.R,
    }
