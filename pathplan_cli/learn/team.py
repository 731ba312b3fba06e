"""REINFORCE for a team (``docs/model.md``, section 13): the reference chunk loop.

The robots share one weight vector ``b = (b1, b2, b3, b_rep?, b_att?)``. The joint
policy is the product of the robots' Boltzmann policies, so an episode's
eligibility is the sum over robots and steps of ``e_k(t)``, and the update is the
one-robot rule of :func:`pathplan_cli.learn.reinforce.apply_update` with the team's
reward. For one robot without interaction terms every number is the one-robot
reference's (:func:`pathplan_cli.learn.reinforce.reference_chunk`).

Per-robot weights (``objective.weight_field: {kind: robot}``): ``b`` is ``(R, 3 + m)``,
row ``i``'s eligibility the sum over robot ``i``'s steps only, the same update row by
row with the team's reward (section 13, "Per-robot weights"); the batch records robot 0's row.
"""

from __future__ import annotations

import numpy as np

from pathplan_cli.config import Experiment
from pathplan_cli.core.records import TeamBatch, pairs
from pathplan_cli.core.team import TeamEpisode, TeamScene, team_rollout
from pathplan_cli.learn.reinforce import LearnerState, apply_update


def record(out: TeamBatch, i: int, ep: TeamEpisode, R: int) -> None:
    """Row ``i`` of ``out`` from one team episode."""
    n = ep.steps
    out.steps[i] = n
    out.collided[i] = False
    for r, rob in enumerate(ep.robots):
        m = rob.steps
        out.robot_steps[i, r] = m
        out.robot_positions[i, r, : m + 1] = rob.positions
        out.robot_positions[i, r, m + 1 :] = rob.positions[-1]  # an arrived robot stays put
        out.robot_velocities[i, r] = 0.0
        out.robot_velocities[i, r, :m] = rob.velocities
        out.robot_collided[i, r] = False
        out.robot_collided[i, r, np.array(rob.collision_steps, dtype=int) - 1] = True
        out.collided[i] |= out.robot_collided[i, r]
        out.robot_arrived[i, r] = rob.arrived
        out.robot_min_clearance[i, r] = rob.min_clearance
        out.robot_R[i, r], out.robot_R_time[i, r], out.robot_R_dist[i, r] = rob.R, rob.R_time, rob.R_dist
    out.pair_collided[i] = False
    index = {p: q for q, p in enumerate(pairs(R))}
    for a, b, t in ep.pair_collisions:
        out.pair_collided[i, index[(a, b)], t - 1] = True
        out.collided[i, t - 1] = True
    out.min_robot_distance[i] = ep.min_robot_distance
    out.positions[i, : n + 1] = out.robot_positions[i, 0, : n + 1]  # robot 0's, standing still once arrived
    out.velocities[i, :n] = out.robot_velocities[i, 0, :n]
    out.arrived[i] = ep.arrived
    out.min_clearance[i] = min(rob.min_clearance for rob in ep.robots)
    out.R[i], out.R_time[i], out.R_dist[i] = ep.R, ep.R_time, ep.R_dist
    out.eligibility[i] = ep.eligibility


def team_chunk(
    team: TeamScene, experiment: Experiment, state: LearnerState, uniforms: np.ndarray, out: TeamBatch
) -> None:
    """Run ``len(uniforms)`` team learning episodes with the NumPy rollout, filling ``out``:
    rollout -> reward -> eligibility -> update -> record, as the one-robot reference."""
    T = experiment.policy.temperature
    out.n = len(uniforms)
    for i, u in enumerate(uniforms):
        out.index[i] = state.episode
        out.b_before[i] = state.b if state.b.ndim == 1 else state.b[0]  # per-robot: robot 0's row
        ep = team_rollout(team, state.b, T, experiment.reward, u)
        apply_update(state, ep.R, ep.eligibility if state.b.ndim == 1 else ep.robot_eligibility, experiment)
        record(out, i, ep, team.size)
        out.b_after[i] = state.b if state.b.ndim == 1 else state.b[0]
