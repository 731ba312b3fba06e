"""Scoring weights on one or several worlds, and REINFORCE over several worlds.

A score is the mean ``R`` (Sect. 4.1) of the stochastic policy (Eq. 7) at fixed
weights over ``n`` episodes per world, averaged over the worlds: one weight
vector must serve every place. Episodes run through
:func:`pathplan_cli.learn.evaluate.episodes_at` (a team's through
:func:`pathplan_cli.learn.team_metrics.team_episodes`, R the team's) seeded with one integer, the same
for every candidate and every world - common random numbers: two candidates
scored with the same seed meet the same uniforms, so their difference is not
sampling noise from different draws. The held-out score is the same function
on a seed no tuner used, and is exactly what ``pathplan evaluate --weights
... --episodes n --seed s`` reports per world.

REINFORCE over several worlds (:func:`reinforce`): one :class:`LearnerState`
(one set of weights, one generator) learns on the worlds in turn, ``chunk``
episodes on world 0, then ``chunk`` on world 1, ... round robin, with the
paper's online rule (Eq. 16) after every episode. On one world it is exactly
``pathplan learn`` with the same seed and episodes, bit for bit.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from pathplan_cli.config import Experiment, World
from pathplan_cli.core.objective import TERMS
from pathplan_cli.core.team import TeamScene, build_scene
from pathplan_cli.errors import PathplanError
from pathplan_cli.learn.budget import Budget
from pathplan_cli.learn.evaluate import checked_rollout, episodes_at
from pathplan_cli.learn.reinforce import LearnerState, run
from pathplan_cli.learn.runner import runner_for
from pathplan_cli.learn.team_metrics import checked_team_rollout, team_episodes, team_stats

TURN = 1000
"""Episodes REINFORCE spends on one world before moving to the next (several worlds)."""


@dataclass
class Score:
    """Mean R over worlds; ``se`` its standard error (episodes random, worlds fixed); per world.

    ``collision_rate``, ``arrival_rate``: fractions of episodes with a collision (a team's: with
    an obstacle or another robot), with an arrival (a team's: every robot), mean over worlds.
    ``team``: a team world's metrics (:func:`~pathplan_cli.learn.team_metrics.team_stats`), by
    world index; empty for one-robot worlds.
    """

    mean: float
    se: float
    per_world: list[float]
    per_world_se: list[float]
    collision_rate: float = 0.0
    arrival_rate: float = 0.0
    team: dict[int, dict] = field(default_factory=dict)


def start_weights(worlds: list[World], experiment: Experiment) -> np.ndarray:
    """The weights a tune starts from, in the shape every world's runner takes: one per column of
    the term matrix (``b1, b2, b3``, then a team's interaction weights), one row per robot with
    per-robot weights, one row per cell with a step field. Refuses per-robot weights on worlds
    of different team sizes (one row per robot cannot serve both)."""
    shapes = {w.name: LearnerState.start(experiment, len(w.team)).b.shape for w in worlds}
    if len(set(shapes.values())) > 1:
        sizes = ", ".join(f"{name}: {len(w.team)} robots" for name, w in zip(shapes, worlds))
        raise PathplanError(
            f"objective.weight_field: per-robot weights tune one row per robot, and these worlds have "
            f"different teams ({sizes}); tune them one at a time, or with shared weights"
        )
    return LearnerState.start(experiment, len(worlds[0].team)).b


def weight_names(worlds: list[World], experiment: Experiment) -> list[str]:
    """A name per tuned weight, in the order of ``start_weights(...).ravel()``: ``b1, b2, b3``, then
    ``b_rep``, ``b_att``; per-robot weights prefixed by the robot (``east.b1``; ``r0.b1`` where
    the worlds name their robots differently), a step field's by the cell (``c0.b1``)."""
    terms = [f"b{k + 1}" for k in range(len(TERMS))]  # the paper's b1, b2, b3
    terms += [f"b_{name}" for name, _ in experiment.objective.interaction_terms()]
    b = start_weights(worlds, experiment)
    if b.ndim == 1:
        return terms
    if experiment.objective.weight_field.kind == "robot":
        names = {tuple(r.name for r in w.team) for w in worlds}
        rows = list(names.pop()) if len(names) == 1 else [f"r{i}" for i in range(len(b))]
    else:
        rows = [f"c{c}" for c in range(len(b))]
    return [f"{row}.{t}" for row in rows for t in terms]


class Worlds:
    """The scenes and compiled runners of the worlds one weight vector is tuned for.

    Worlds may be teams (``robots:``, or interaction terms): then a score is the team's R and its
    metrics, as ``pathplan evaluate`` gives them. ``x0``: the start weights (:func:`start_weights`);
    weights given flat are reshaped to it. ``simulated`` counts every episode this object's
    runners simulate (an independent check on :class:`~pathplan_cli.learn.budget.Budget`).
    """

    def __init__(self, worlds: list[World], experiment: Experiment) -> None:
        self.worlds = worlds
        self.experiment = experiment
        self.x0 = start_weights(worlds, experiment)
        self.names = weight_names(worlds, experiment)
        self.scenes = [build_scene(w, experiment) for w in worlds]
        self.notes: list[str] = []
        self.runners = []
        self.simulated = 0
        for w, scene in zip(worlds, self.scenes):
            runner, why = runner_for(scene, experiment)
            if why:
                self.notes.append(f"{w.name}: {why}")
            self.runners.append(self._counting(runner))

    def __len__(self) -> int:
        return len(self.scenes)

    def shaped(self, weights) -> np.ndarray:
        """``weights`` (flat, as the tuners propose them, or already shaped) in the runners' shape."""
        return np.asarray(weights, float).reshape(self.x0.shape)

    def _counting(self, runner: Callable) -> Callable:
        def counted(scene, experiment, state, uniforms, out) -> None:
            self.simulated += len(uniforms)
            runner(scene, experiment, state, uniforms, out)

        return counted

    def check(self, weights: np.ndarray) -> None:
        """Refuse weights whose ``E_v`` overflows on some world (the deterministic path is tried)."""
        b = self.shaped(weights)
        for scene in self.scenes:
            if isinstance(scene, TeamScene):
                checked_team_rollout(scene, self.experiment, b)
            else:
                checked_rollout(scene, self.experiment, b)

    def score(self, weights: np.ndarray, n: int, seed: int) -> Score:
        """Mean R of ``n`` stochastic episodes per world at ``weights``, seeded with ``seed`` on every world."""
        b = self.shaped(weights)
        means, ses, coll, arr, team = [], [], [], [], {}
        for k, (scene, runner) in enumerate(zip(self.scenes, self.runners)):
            if isinstance(scene, TeamScene):  # as `evaluate` scores a team
                a = team_episodes(scene, self.experiment, b, n, seed, runner)
                team[k] = team_stats(a)
                collided = a["rr"] | a["ro"]
            else:
                a = episodes_at(scene, self.experiment, b, n, seed, runner)
                collided = a["collided"]
            means.append(float(a["R"].mean()))  # as `evaluate` computes it
            ses.append(float(a["R"].std(ddof=1) / np.sqrt(n)) if n > 1 else 0.0)
            coll.append(float(collided.mean()))
            arr.append(float(a["arrived"].mean()))
        W = len(means)
        se = float(np.sqrt(np.sum(np.square(ses))) / W)
        return Score(float(np.mean(means)), se, means, ses, float(np.mean(coll)), float(np.mean(arr)), team)


def reinforce(
    worlds: Worlds,
    budget: Budget,
    seed: int,
    on_turn: Callable[[LearnerState, float], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> LearnerState:
    """The paper's online rule (Eq. 16) for ``budget.left`` episodes, round robin over the worlds.

    Starts at the experiment's weights with ``default_rng(seed)``; ``on_turn(state, mean_R)``
    after each turn of :data:`TURN` episodes (``mean_R``: that turn's learning episodes).
    """
    e = worlds.experiment.model_copy(update={"learning": worlds.experiment.learning.model_copy(update={"seed": seed})})
    state = LearnerState.start(e, len(worlds.worlds[0].team))  # rows: start_weights' shape
    turn = 0
    while budget.left > 0 and not (should_stop is not None and should_stop()):
        k = turn % len(worlds)
        n = min(TURN, budget.left)
        budget.charge(n)
        rs: list[float] = []
        run(
            worlds.scenes[k],
            e,
            state,
            state.episode + n,
            runner=worlds.runners[k],
            on_chunk=lambda batch, _s, rs=rs: rs.extend(batch.R[: batch.n].tolist()),
        )
        if on_turn is not None:
            on_turn(state, float(np.mean(rs)))
        turn += 1
    return state
