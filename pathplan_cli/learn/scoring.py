"""Scoring weights on one or several worlds, and REINFORCE over several worlds.

A score is the mean ``R`` (Sect. 4.1) of the stochastic policy (Eq. 7) at fixed
weights over ``n`` episodes per world, averaged over the worlds: one weight
vector must serve every place. Episodes run through
:func:`pathplan_cli.learn.evaluate.episodes_at` seeded with one integer, the same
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
from dataclasses import dataclass

import numpy as np

from pathplan_cli.config import Experiment, World
from pathplan_cli.core.objective import Scene
from pathplan_cli.core.team import one_robot
from pathplan_cli.learn.budget import Budget
from pathplan_cli.learn.evaluate import checked_rollout, episodes_at
from pathplan_cli.learn.reinforce import LearnerState, run
from pathplan_cli.learn.runner import runner_for

TURN = 1000
"""Episodes REINFORCE spends on one world before moving to the next (several worlds)."""


@dataclass
class Score:
    """Mean R over worlds; ``se`` its standard error (episodes random, worlds fixed); per world.

    ``collision_rate``, ``arrival_rate``: fractions of episodes with a collision, with an arrival, mean over worlds.
    """

    mean: float
    se: float
    per_world: list[float]
    per_world_se: list[float]
    collision_rate: float = 0.0
    arrival_rate: float = 0.0


class Worlds:
    """The scenes and compiled runners of the worlds one weight vector is tuned for.

    ``simulated`` counts every episode this object's runners simulate (an
    independent check on :class:`~pathplan_cli.learn.budget.Budget`).
    """

    def __init__(self, worlds: list[World], experiment: Experiment) -> None:
        self.worlds = worlds
        self.experiment = experiment
        for w in worlds:
            one_robot(w, experiment, "tune")
        self.scenes = [Scene.build(w, experiment) for w in worlds]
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

    def _counting(self, runner: Callable) -> Callable:
        def counted(scene, experiment, state, uniforms, out) -> None:
            self.simulated += len(uniforms)
            runner(scene, experiment, state, uniforms, out)

        return counted

    def check(self, weights: np.ndarray) -> None:
        """Refuse weights whose ``E_v`` overflows on some world (the deterministic path is tried)."""
        for scene in self.scenes:
            checked_rollout(scene, self.experiment, np.asarray(weights, float))

    def score(self, weights: np.ndarray, n: int, seed: int) -> Score:
        """Mean R of ``n`` stochastic episodes per world at ``weights``, seeded with ``seed`` on every world."""
        means, ses, coll, arr = [], [], [], []
        for scene, runner in zip(self.scenes, self.runners):
            a = episodes_at(scene, self.experiment, np.asarray(weights, float), n, seed, runner)
            means.append(float(a["R"].mean()))  # as `evaluate` computes it
            ses.append(float(a["R"].std(ddof=1) / np.sqrt(n)) if n > 1 else 0.0)
            coll.append(float(a["collided"].mean()))
            arr.append(float(a["arrived"].mean()))
        W = len(means)
        se = float(np.sqrt(np.sum(np.square(ses))) / W)
        return Score(float(np.mean(means)), se, means, ses, float(np.mean(coll)), float(np.mean(arr)))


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
    state = LearnerState.start(e)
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
