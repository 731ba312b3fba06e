"""REINFORCE on the objective's weights (Eq. 13-16; Sect. 3.2, last paragraph).

The paper's online rule updates after every episode ``l``:

    b_k <- b_k + epsilon * R(l) * sum_t e_k(t)               (Eq. 16 without E[...])

Variants, each off by default (not in the paper):

* ``batch = B > 1``: B episodes at frozen ``b``, one summed update - a
  sample estimate of the expectation ``E[...]`` in Eq. (16);
* ``baseline = N > 0``: ``R`` replaced by ``R - Rbar`` with ``Rbar`` a running
  mean of past rewards (the exact mean for the first N episodes, then an
  exponential mean of time constant N): lower variance, same expected step;
* ``clip_weights``: every ``b_k`` clipped at 0 after each update.

A weight field (``objective.weight_field``, Sect. 4.3) makes ``b`` and ``grad``
``(C, 3)``, one row per cell, and the eligibility of row ``c`` the sum of
``e_k(t)`` over the steps taken in cell ``c``; the rule is the same, row by row.
A team's per-robot weights (``kind: robot``) are such a field, row ``i`` robot ``i``'s; a team shares
one vector otherwise, its eligibility summed over robots (``docs/model.md``, section 13).

Phases per episode: rollout -> reward -> eligibility -> update -> record.
The loop runs in chunks of episodes; a chunk reads ``rng.random((n, max_steps))``
(the randomness contract of :mod:`pathplan_cli.core.episode`), so chunk boundaries,
checkpoints and resumes do not change a single bit of the result.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from pathplan_cli.config import Experiment
from pathplan_cli.core.field import start_field
from pathplan_cli.core.objective import Scene, field_cells
from pathplan_cli.core.records import EpisodeBatch, pairs
from pathplan_cli.core.team import TeamEpisode, TeamScene, team_rollout

CHUNK_STEPS = 1_000_000
"""A chunk holds at most this many episode steps (about 40 MB of buffers), or one batch if that is larger."""


@dataclass
class LearnerState:
    """Everything needed to continue a run exactly: weights, counters, RNG.

    b (3,): current weights, or (C, 3) a weight field's, one row per cell; episode:
    episodes done; baseline: running mean of R; grad (like b): update summed so far in
    the current batch; rng: the run's generator.
    """

    b: np.ndarray
    rng: np.random.Generator
    episode: int = 0
    baseline: float = 0.0
    grad: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @classmethod
    def start(cls, experiment: Experiment, robots: int = 1) -> LearnerState:
        """At the initial weights: (3,), a team's (3 + m,); a step field's (C, 3); a team of
        ``robots`` with per-robot weights (``kind: robot``) one row per robot (R, 3 + m)."""
        b = np.array(experiment.objective.initial_weights(), dtype=float)  # (3,), a team's (3 + m,)
        wf = experiment.objective.weight_field
        if wf is not None and wf.kind == "robot":
            b = np.tile(b, (robots, 1))
        elif wf is not None:
            b = start_field(b, field_cells(experiment))
        return cls(b=b, rng=np.random.default_rng(experiment.learning.seed), grad=np.zeros(b.shape))

    def to_dict(self) -> dict:
        return {
            "b": self.b.tolist(),
            "episode": self.episode,
            "baseline": self.baseline,
            "grad": self.grad.tolist(),
            "rng": self.rng.bit_generator.state,
        }

    @classmethod
    def from_dict(cls, d: dict) -> LearnerState:
        rng = np.random.default_rng()
        rng.bit_generator.state = d["rng"]
        return cls(
            b=np.array(d["b"], dtype=float),
            rng=rng,
            episode=int(d["episode"]),
            baseline=float(d["baseline"]),
            grad=np.array(d["grad"], dtype=float),
        )


def apply_update(state: LearnerState, R: float, elig: np.ndarray, experiment: Experiment) -> None:
    """Accumulate one episode's ``(R - Rbar) * sum_t e_k(t)`` and update ``b`` at the end of a batch."""
    lp = experiment.learning
    adv = R
    if lp.baseline > 0:
        adv = R - state.baseline
        rate = max(1.0 / (state.episode + 1), 1.0 / lp.baseline)
        state.baseline += rate * (R - state.baseline)
    state.grad += adv * elig
    state.episode += 1
    if state.episode % lp.batch == 0:
        state.b += lp.epsilon * state.grad  # Eq. (16)
        state.grad[:] = 0.0
        if lp.clip_weights:
            np.maximum(state.b, 0.0, out=state.b)


def reference_chunk(
    scene: Scene | TeamScene, experiment: Experiment, state: LearnerState, uniforms: np.ndarray, out: EpisodeBatch
) -> None:
    """Run ``len(uniforms)`` learning episodes with the readable NumPy rollout, filling ``out``:
    rollout -> reward -> eligibility -> update -> record, for a robot alone (a team of one) or a team.

    The definition the compiled loop must match (:mod:`pathplan_cli.fast.loop`).
    """
    team = scene if isinstance(scene, TeamScene) else TeamScene.alone(scene)
    T = experiment.policy.temperature
    out.n = len(uniforms)
    c0 = team.robots[0].cell(team.robots[0].start) if team.n_cells > 1 else 0  # the record's weights: robot 0's
    for i, u in enumerate(uniforms):
        out.index[i] = state.episode
        out.b_before[i] = team.rows(state.b)[0, c0]
        ep = team_rollout(team, state.b, T, experiment.reward, u)  # rollout, reward, eligibility
        apply_update(state, ep.R, ep.gradient, experiment)  # update
        record(out, i, ep)
        out.b_after[i] = team.rows(state.b)[0, c0]


def record(out: EpisodeBatch, i: int, ep: TeamEpisode) -> None:
    """Row ``i`` of ``out`` from one episode (every robot's arrays, then the team's)."""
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
    index = {p: q for q, p in enumerate(pairs(len(ep.robots)))}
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


ChunkRunner = Callable[[Scene | TeamScene, Experiment, LearnerState, np.ndarray, EpisodeBatch], None]


def run(
    scene: Scene,
    experiment: Experiment,
    state: LearnerState,
    until: int,
    *,
    runner: ChunkRunner = reference_chunk,
    chunk: int = 1000,
    on_chunk: Callable[[EpisodeBatch, LearnerState], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> LearnerState:
    """Learn until ``state.episode == until`` (or ``should_stop()``), chunk by chunk.

    ``on_chunk(batch, state)`` is called after every chunk (logging, progress,
    checkpoints); the batch buffer is reused, so a sink that keeps it must copy.
    Chunks end on batch boundaries so that a stop or checkpoint never splits a batch.
    """
    B = experiment.learning.batch
    chunk = min(chunk, max(1, CHUNK_STEPS // scene.max_steps))  # bounded buffers for long episodes
    chunk = max(B, chunk - chunk % B)
    buf = scene.new_batch(chunk)
    while state.episode < until:
        if should_stop is not None and should_stop():
            break
        n = min(chunk, until - state.episode)
        uniforms = state.rng.random((n, scene.draws))  # a team of R reads R per step
        runner(scene, experiment, state, uniforms, buf)
        if on_chunk is not None:
            on_chunk(buf, state)
    return state
