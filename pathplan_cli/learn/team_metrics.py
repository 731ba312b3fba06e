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
from pathplan_cli.core.records import TeamBatch, pairs
from pathplan_cli.core.team import TeamEpisode, TeamScene, team_rollout
from pathplan_cli.errors import PathplanError
from pathplan_cli.learn.reinforce import ChunkRunner, LearnerState, reference_chunk, run


def checked_team_rollout(team: TeamScene, experiment: Experiment, weights, uniforms=None) -> TeamEpisode:
    """:func:`team_rollout`, refusing weights whose ``E_v`` overflows (as ``learn.evaluate.checked_rollout``)."""
    b = np.asarray(weights, float)
    with np.errstate(all="ignore"):  # overflow is reported below, in the user's terms
        ep = team_rollout(team, b, experiment.policy.temperature, experiment.reward, uniforms)
    if not all(np.isfinite(r.energy).all() and np.isfinite(r.prob).all() for r in ep.robots):
        shown = "; ".join("(" + ", ".join(f"{x:g}" for x in row) + ")" for row in np.atleast_2d(b))
        raise PathplanError(f"weights b = {shown}: E_v = b·E overflows float64 (--weights or objective.weights)")
    return ep


def team_episodes(
    team: TeamScene, experiment: Experiment, weights, episodes: int, seed: int, runner: ChunkRunner = reference_chunk
) -> dict[str, np.ndarray]:
    """One row per stochastic episode at fixed ``weights``: R, arrived (all), rr (a robot-robot
    collision), ro (a robot-obstacle collision), makespan, sum_arrival (NaN unless all
    arrived), min_distance, max_distance (:func:`max_distance`), robot_arrived (n, R)."""
    b = np.array(team.rows(weights)).reshape(-1, team.n_terms)  # every weight row, as the runners take them
    frozen = experiment.model_copy(
        update={"learning": experiment.learning.model_copy(update={"epsilon": 0.0, "batch": 1, "baseline": 0})}
    )
    state = LearnerState(b=b, rng=np.random.default_rng(seed), grad=np.zeros(b.shape))
    cols: dict[str, list] = {k: [] for k in ("R", "arrived", "rr", "ro", "makespan", "sum_arrival", "min_distance",
                                             "max_distance", "robot_arrived")}  # fmt: skip

    def collect(batch: TeamBatch, _state) -> None:
        n = batch.n
        arrived = batch.arrived[:n].copy()
        cols["R"].append(batch.R[:n].copy())
        cols["arrived"].append(arrived)
        cols["rr"].append(batch.pair_collided[:n].any(axis=(1, 2)))
        cols["ro"].append(batch.robot_collided[:n].any(axis=(1, 2)))
        cols["makespan"].append(np.where(arrived, batch.steps[:n], np.nan))
        cols["sum_arrival"].append(np.where(arrived, batch.robot_steps[:n].sum(axis=1), np.nan))
        cols["min_distance"].append(batch.min_robot_distance[:n].copy())
        cols["robot_arrived"].append(batch.robot_arrived[:n].copy())
        cols["max_distance"].append(max_distance(batch))

    run(team, frozen, state, episodes, runner=runner, on_chunk=collect)
    return {k: np.concatenate(v) for k, v in cols.items()}


def max_distance(batch: TeamBatch) -> np.ndarray:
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
    ok = rows["arrived"] & ~rows["rr"] & ~rows["ro"]
    arrived = rows["arrived"]

    def mean_where(x: np.ndarray):
        return float(np.nanmean(x)) if arrived.any() else None

    return {
        "episodes": int(len(ok)),
        "success_rate": float(ok.mean()),
        "robot_robot_collision_rate": float(rows["rr"].mean()),
        "robot_obstacle_collision_rate": float(rows["ro"].mean()),
        "all_arrived_rate": float(arrived.mean()),
        "robot_arrival_rate": float(rows["robot_arrived"].mean()),
        "makespan": mean_where(rows["makespan"]),
        "sum_of_arrival_times": mean_where(rows["sum_arrival"]),
        "min_inter_robot_distance": float(rows["min_distance"].mean()),
        "max_inter_robot_distance": float(rows["max_distance"].mean()),
        "R": float(rows["R"].mean()),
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
