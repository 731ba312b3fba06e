"""Black-box tuners of the weights ``b`` of Eq. (1): they propose, a score comes back.

``b`` is every weight the experiment's objective has, flat: ``b1, b2, b3``, a
team's interaction weights after them, and with per-robot weights every robot's
row (``d`` weights in all, the size of the start weights ``x0``). Every tuner
searches the box ``[lo, hi]^d`` on a log scale (the weights are
positive and only their ratios and their scale against ``T`` matter, Eq. 7):

* ``random``: each candidate drawn log-uniformly per weight in the box;
* ``cma``: CMA-ES (the ``cma`` package) on ``ln b``, started at the
  experiment's weights with ``sigma0`` a quarter of the box's ``ln`` width,
  bounded by the box; when it stops (converged or flat) it restarts at the
  experiment's weights with twice the population (IPOP);
* ``tpe``: Optuna's TPE sampler, ``b_k`` as log-scale floats in the box, one
  trial at a time.

:func:`search` drives any of them against a score function and a
:class:`~pathplan_cli.learn.budget.Budget`: it asks for no more candidates than
the budget can score, charges each score before it is computed, and returns
the best-scored weights. A tuner's own randomness comes from ``seed``, so the
same seed gives the same candidates.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from pathplan_cli.learn.budget import Budget

RANDOM_BATCH = 16
"""Random candidates proposed at once (scored in parallel where an executor has workers)."""
TPE_MAX_TRIALS = 200
"""TPE's cost per trial grows with the trials so far; above this many, n per score is raised instead."""


class Tuner:
    """Proposes candidates (``ask``), learns from their scores (``tell``, higher is better)."""

    name = "tuner"

    def ask(self, most: int) -> list[np.ndarray]:
        raise NotImplementedError

    def tell(self, candidates: list[np.ndarray], scores: list[float]) -> None:
        raise NotImplementedError


class RandomSearch(Tuner):
    name = "random"

    def __init__(self, box: tuple[float, float], dim: int, seed: int) -> None:
        self.lo, self.hi = math.log(box[0]), math.log(box[1])
        self.dim = dim
        self.rng = np.random.default_rng([seed, 1])

    def ask(self, most: int) -> list[np.ndarray]:
        return [np.exp(self.rng.uniform(self.lo, self.hi, self.dim)) for _ in range(min(most, RANDOM_BATCH))]

    def tell(self, candidates, scores) -> None:
        pass


class CMA(Tuner):
    name = "cma"

    def __init__(self, box: tuple[float, float], x0: np.ndarray, seed: int) -> None:
        self.lo, self.hi = math.log(box[0]), math.log(box[1])
        self.x0 = np.log(np.asarray(x0, float).ravel())
        self.seed = seed
        self.restarts = 0
        self.popsize = 4 + int(3 * math.log(len(self.x0)))  # cma's default: 7 for 3 dimensions
        self._start()

    def _start(self) -> None:
        import cma

        opts = {
            "seed": self.seed * 100 + self.restarts + 1,  # cma: 0 means "from the clock"
            "bounds": [[self.lo] * len(self.x0), [self.hi] * len(self.x0)],
            "popsize": self.popsize,
            "verbose": -9,
        }
        self.es = cma.CMAEvolutionStrategy(self.x0.tolist(), (self.hi - self.lo) / 4, opts)
        self._asked: list[np.ndarray] = []

    def ask(self, most: int) -> list[np.ndarray]:
        if self.es.stop():
            self.restarts += 1
            self.popsize *= 2  # IPOP
            self._start()
        self._asked = [np.asarray(x, float) for x in self.es.ask()]
        return [np.exp(x) for x in self._asked[:most]]  # a cut generation is never told: the tune ends

    def tell(self, candidates, scores) -> None:
        if len(scores) == len(self._asked):
            self.es.tell(self._asked, [-s for s in scores])  # cma minimises


class TPE(Tuner):
    name = "tpe"

    def __init__(self, box: tuple[float, float], names: list[str], seed: int) -> None:
        import optuna

        optuna.logging.set_verbosity(optuna.logging.WARNING)
        self.box = box
        self.names = names
        self.study = optuna.create_study(direction="maximize", sampler=optuna.samplers.TPESampler(seed=seed))
        self._trials: list = []

    def ask(self, most: int) -> list[np.ndarray]:
        trial = self.study.ask()
        self._trials = [trial]
        return [np.array([trial.suggest_float(name, *self.box, log=True) for name in self.names])]

    def tell(self, candidates, scores) -> None:
        for trial, s in zip(self._trials, scores):
            self.study.tell(trial, s)


def make(method: str, box: tuple[float, float], x0: np.ndarray, seed: int, names: list[str] | None = None) -> Tuner:
    """A tuner of ``x0.size`` weights; ``names``: TPE's parameter names (default ``b1, b2, ...``)."""
    dim = np.size(x0)
    if method == "random":
        return RandomSearch(box, dim, seed)
    if method == "cma":
        return CMA(box, x0, seed)
    if method == "tpe":
        return TPE(box, names or [f"b{k + 1}" for k in range(dim)], seed)
    raise ValueError(f"no black-box tuner {method!r}")


def episodes_per_eval(method: str, n: int, budget: int, n_worlds: int) -> int:
    """``n``, raised for TPE so that the budget buys at most :data:`TPE_MAX_TRIALS` trials."""
    if method == "tpe":
        return max(n, math.ceil(budget / (n_worlds * TPE_MAX_TRIALS)))
    return n


@dataclass
class Evaluation:
    """One scored candidate: its index, weights, score and the budget used once it was scored."""

    index: int
    weights: np.ndarray
    score: float
    used: int


def search(
    tuner: Tuner,
    score_batch: Callable[[list[np.ndarray]], list[float]],
    cost: int,
    budget: Budget,
    on_eval: Callable[[Evaluation], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> Evaluation | None:
    """Ask, score, tell until the budget cannot pay one more score of ``cost`` episodes.

    ``score_batch(candidates)`` scores several candidates (in parallel where it can).
    Returns the best-scored evaluation (the first of equal ones), ``None`` if none fit.
    """
    best: Evaluation | None = None
    index = 0
    while budget.can(cost) and not (should_stop is not None and should_stop()):
        cands = tuner.ask(budget.left // cost)
        for _ in cands:
            budget.charge(cost)  # before any is simulated
        used0 = budget.used - cost * len(cands)
        scores = score_batch(cands)
        for i, (b, s) in enumerate(zip(cands, scores)):
            ev = Evaluation(index, np.asarray(b, float), float(s), used0 + cost * (i + 1))
            index += 1
            if best is None or ev.score > best.score:
                best = ev
            if on_eval is not None:
                on_eval(ev)
        tuner.tell(cands, scores)
    return best
