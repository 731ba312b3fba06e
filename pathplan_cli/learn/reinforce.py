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
A team's per-robot weights (``kind: robot``) are such a field, row ``i`` robot ``i``'s.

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
from pathplan_cli.core.episode import rollout
from pathplan_cli.core.field import as_field, start_field
from pathplan_cli.core.objective import Scene, field_cells
from pathplan_cli.core.records import EpisodeBatch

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


def episode_elig(state: LearnerState, ep) -> np.ndarray:
    """The eligibility the update uses: ``sum_t e_k(t)`` (3,), or per cell (C, 3) for a field."""
    return ep.eligibility if state.b.ndim == 1 else ep.cell_eligibility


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
    scene: Scene, experiment: Experiment, state: LearnerState, uniforms: np.ndarray, out: EpisodeBatch
) -> None:
    """Run ``len(uniforms)`` learning episodes with the readable NumPy rollout, filling ``out``.

    The definition the compiled kernel must match (:func:`pathplan_cli.fast.chunk.learn_chunk`).
    """
    T = experiment.policy.temperature
    out.n = len(uniforms)
    c0 = scene.cell(scene.start)  # a field run records the weights of the start's cell
    for i, u in enumerate(uniforms):
        out.index[i] = state.episode
        out.b_before[i] = as_field(state.b)[c0]
        ep = rollout(scene, state.b, T, experiment.reward, u)  # rollout, reward, eligibility
        apply_update(state, ep.R, episode_elig(state, ep), experiment)  # update
        n = ep.steps  # record
        out.steps[i] = n
        out.positions[i, : n + 1] = ep.positions
        out.velocities[i, :n] = ep.velocities
        out.collided[i] = False
        out.collided[i, np.array(ep.collision_steps, dtype=int) - 1] = True
        out.arrived[i] = ep.arrived
        out.min_clearance[i] = ep.min_clearance
        out.R[i], out.R_time[i], out.R_dist[i] = ep.R, ep.R_time, ep.R_dist
        out.eligibility[i] = ep.eligibility
        out.b_after[i] = as_field(state.b)[c0]


ChunkRunner = Callable[[Scene, Experiment, LearnerState, np.ndarray, EpisodeBatch], None]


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
