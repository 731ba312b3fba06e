"""The ways ``pathplan tune`` tunes the weights ``b`` of Eq. (1): a registry of methods.

Each method is one class in :data:`REGISTRY` (``@register``), carrying its
name, its line of help, its limits (:meth:`Method.limits`, the least budget)
and the episodes one evaluation costs (:meth:`Method.episodes_per_eval`);
``pathplan tune``'s checks, its help and ``runs.tune`` read them from here.

``b`` is every weight the experiment's objective has, flat: ``b1, b2, b3``, a
team's interaction weights after them, and with per-robot weights every robot's
row (``d`` weights in all, the size of the start weights ``x0``). ``reinforce``
learns them online (Eq. 16), ``fixed`` keeps the experiment's. The black-box
tuners (:class:`Tuner`: they propose, a score comes back) search the box
``[lo, hi]^d`` on a log scale (the weights are positive and only their ratios
and their scale against ``T`` matter, Eq. 7):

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
from typing import Any, ClassVar

import numpy as np

from pathplan_cli.errors import PathplanError
from pathplan_cli.learn.budget import Budget

RANDOM_BATCH = 16
"""Random candidates proposed at once (scored in parallel where an executor has workers)."""
TPE_MAX_TRIALS = 200
"""TPE's cost per trial grows with the trials so far; above this many, n per score is raised instead."""


@dataclass
class Task:
    """What a method tunes with. ``worlds``: a :class:`~pathplan_cli.learn.scoring.Worlds`; ``n``: episodes
    per world per score; ``score_batch(candidates)``: their scores; ``record(index, used, b, score, held)``
    after every evaluation (``held``: the weights the method would return now)."""

    worlds: Any
    budget: Budget
    seed: int
    box: tuple[float, float]
    x0: np.ndarray
    n: int
    score_batch: Callable[[list[np.ndarray]], list[float]]
    record: Callable[[int, int, np.ndarray, float, np.ndarray], None]
    should_stop: Callable[[], bool] | None = None


REGISTRY: dict[str, type[Method]] = {}
"""Every method by name, in the order ``pathplan tune --help`` lists them."""


def register(cls: type[Method]) -> type[Method]:
    """Add a method to :data:`REGISTRY` under its ``name``."""
    REGISTRY[cls.name] = cls
    return cls


def get(name: str) -> type[Method]:
    """The method called ``name``; an exit-2 error naming ``--method`` and the choices otherwise."""
    if name not in REGISTRY:
        raise PathplanError(f"--method {name}: unknown method; choose one of {', '.join(REGISTRY)}")
    return REGISTRY[name]


def help_text() -> str:
    """``"a (what a is), b (...) or c (...)."``: every registered method, for ``--method``'s help."""
    items = [f"{k} ({m.help})" for k, m in REGISTRY.items()]
    return (", ".join(items[:-1]) + " or " if len(items) > 1 else "") + items[-1] + "."


class Method:
    """A way to tune. A subclass sets ``name`` and ``help`` and implements :meth:`run`."""

    name: ClassVar[str]
    help: ClassVar[str]
    """What it is, in a few words, for ``--help`` (docs/tuning.md has the table)."""
    least_budget: ClassVar[int] = 1
    """The smallest ``--budget`` it accepts."""
    scores: ClassVar[bool] = False
    """Whether it scores candidates on ``--episodes-per-eval`` episodes per world."""

    @classmethod
    def spends(cls, budget: int) -> int:
        """The episodes of ``--budget`` it may simulate."""
        return budget

    @classmethod
    def episodes_per_eval(cls, n: int, budget: int, n_worlds: int) -> int:
        """The episodes per world of one score, from ``--episodes-per-eval n``."""
        return n

    @classmethod
    def limits(cls, budget: int, n: int, n_worlds: int, box: tuple[float, float], x0: np.ndarray) -> None:
        """Raise a PathplanError naming the option if this method cannot run with these (checked) options."""

    @classmethod
    def run(cls, task: Task) -> np.ndarray:
        """Tune within ``task.budget``; returns the weights in the runners' shape."""
        raise NotImplementedError


@register
class Reinforce(Method):
    name = "reinforce"
    help = "the paper's rule, Eq. 16"

    @classmethod
    def run(cls, task: Task) -> np.ndarray:
        from pathplan_cli.learn import scoring  # the compiled loop: loaded only when tuning

        turns = [0]

        def on_turn(state, mean_R: float) -> None:
            task.record(turns[0], task.budget.used, state.b, mean_R, state.b)
            turns[0] += 1

        state = scoring.reinforce(task.worlds, task.budget, task.seed, on_turn=on_turn, should_stop=task.should_stop)
        return state.b.copy()


class Tuner(Method):
    """A black-box tuner: proposes candidates (``ask``), learns from their scores (``tell``, higher is better).

    A subclass implements ``__init__(box, x0, seed, names)``, ``ask`` and ``tell``; one evaluation is a
    score of ``n`` episodes on every world, and a budget smaller than one is refused."""

    scores = True

    def ask(self, most: int) -> list[np.ndarray]:
        raise NotImplementedError

    def tell(self, candidates: list[np.ndarray], scores: list[float]) -> None:
        raise NotImplementedError

    @classmethod
    def limits(cls, budget, n, n_worlds, box, x0) -> None:
        if budget < n * n_worlds:
            raise PathplanError(
                f"--budget {budget}: smaller than one evaluation (--episodes-per-eval {n} x {n_worlds} "
                f"world{'s' if n_worlds > 1 else ''} = {n * n_worlds} episodes)"
            )

    @classmethod
    def run(cls, task: Task) -> np.ndarray:
        tuner = cls(task.box, task.x0, task.seed, task.worlds.names)
        held: list[Evaluation | None] = [None]

        def on_eval(ev: Evaluation) -> None:
            if held[0] is None or ev.score > held[0].score:
                held[0] = ev
            task.record(ev.index, ev.used, ev.weights, ev.score, held[0].weights)

        cost = task.n * len(task.worlds)
        top = search(tuner, task.score_batch, cost, task.budget, on_eval=on_eval, should_stop=task.should_stop)
        return task.worlds.shaped(top.weights) if top is not None else task.x0


@register
class RandomSearch(Tuner):
    name = "random"
    help = "log-uniform in the box"

    def __init__(self, box: tuple[float, float], x0: np.ndarray, seed: int, names: list[str] | None = None) -> None:
        self.lo, self.hi = math.log(box[0]), math.log(box[1])
        self.dim = np.size(x0)
        self.rng = np.random.default_rng([seed, 1])

    def ask(self, most: int) -> list[np.ndarray]:
        return [np.exp(self.rng.uniform(self.lo, self.hi, self.dim)) for _ in range(min(most, RANDOM_BATCH))]

    def tell(self, candidates, scores) -> None:
        pass


@register
class CMA(Tuner):
    name = "cma"
    help = "CMA-ES"

    def __init__(self, box: tuple[float, float], x0: np.ndarray, seed: int, names: list[str] | None = None) -> None:
        self.lo, self.hi = math.log(box[0]), math.log(box[1])
        self.x0 = np.log(np.asarray(x0, float).ravel())
        self.seed = seed
        self.restarts = 0
        self.popsize = 4 + int(3 * math.log(len(self.x0)))  # cma's default: 7 for 3 dimensions
        self._start()

    @classmethod
    def limits(cls, budget, n, n_worlds, box, x0) -> None:
        super().limits(budget, n, n_worlds, box, x0)
        x = np.asarray(x0, float).ravel()
        lo, hi = box
        if not ((x >= lo) & (x <= hi)).all():
            raise PathplanError(
                f"--box {lo:g},{hi:g}: cma starts at the experiment's weights ({', '.join(f'{v:g}' for v in x)}), "
                "which lie outside it"
            )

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


@register
class TPE(Tuner):
    name = "tpe"
    help = "Optuna's TPE"

    def __init__(self, box: tuple[float, float], x0: np.ndarray, seed: int, names: list[str] | None = None) -> None:
        import optuna

        optuna.logging.set_verbosity(optuna.logging.WARNING)
        self.box = box
        self.names = names or [f"b{k + 1}" for k in range(np.size(x0))]
        self.study = optuna.create_study(direction="maximize", sampler=optuna.samplers.TPESampler(seed=seed))
        self._trials: list = []

    @classmethod
    def episodes_per_eval(cls, n: int, budget: int, n_worlds: int) -> int:
        """``n``, raised so that the budget buys at most :data:`TPE_MAX_TRIALS` trials."""
        return max(n, math.ceil(budget / (n_worlds * TPE_MAX_TRIALS)))

    def ask(self, most: int) -> list[np.ndarray]:
        trial = self.study.ask()
        self._trials = [trial]
        return [np.array([trial.suggest_float(name, *self.box, log=True) for name in self.names])]

    def tell(self, candidates, scores) -> None:
        for trial, s in zip(self._trials, scores):
            self.study.tell(trial, s)


@register
class Fixed(Method):
    name = "fixed"
    help = "the experiment's weights, no tuning"
    least_budget = 0

    @classmethod
    def spends(cls, budget: int) -> int:
        return 0

    @classmethod
    def run(cls, task: Task) -> np.ndarray:
        return task.x0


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
        if not cands:  # the tuner has nothing more to try
            break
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
