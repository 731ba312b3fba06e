"""Score fixed weights: the deterministic path and the stochastic policy's statistics.

No learning happens here: episodes run through the same chunk runner as
``learn`` with ``epsilon = 0``, so ``b`` stays fixed and the randomness
contract is the same (``n`` episodes read ``rng.random((n, max_steps))``).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from pathplan_cli.config import Experiment
from pathplan_cli.core.episode import Episode
from pathplan_cli.core.field import start_field
from pathplan_cli.core.objective import Scene
from pathplan_cli.core.records import EpisodeBatch
from pathplan_cli.core.team import rollout
from pathplan_cli.errors import PathplanError
from pathplan_cli.learn.reinforce import ChunkRunner, LearnerState, reference_chunk, run


def checked_rollout(
    scene: Scene, experiment: Experiment, weights: np.ndarray, uniforms: np.ndarray | None = None
) -> Episode:
    """:func:`rollout`, refusing weights so large that ``E_v = b·E`` or ``pi`` is not finite.
    ``weights``: (3,), or (C, 3) a weight field's for ``scene.cells``."""
    b = np.asarray(weights, float)
    with np.errstate(all="ignore"):  # overflow is reported below, in the user's terms
        ep = rollout(scene, b, experiment.policy.temperature, experiment.reward, uniforms)
    if not (np.isfinite(ep.energy).all() and np.isfinite(ep.prob).all()):
        t = int(np.flatnonzero(~(np.isfinite(ep.energy) & np.isfinite(ep.prob)))[0]) + 1
        raise PathplanError(
            f"weights b = ({', '.join(f'{x:g}' for x in b.ravel()[:3])}{', ...' if b.size > 3 else ''}): E_v = b·E overflows float64 at step t = {t} "
            "(--weights or objective.weights; use weights of a sane magnitude, e.g. below 1e6)"
        )
    return ep


def deterministic(scene: Scene, experiment: Experiment, weights: np.ndarray) -> Episode:
    """The ``T -> 0`` path of the paper's Figs. 5-6 (argmin at every step); refuses overflowing weights."""
    return checked_rollout(scene, experiment, weights)


class Moments:
    """Count, mean and sum of squared deviations of the non-NaN values of a stream of arrays,
    merged chunk by chunk (Chan et al.), so memory does not grow with the episodes."""

    def __init__(self) -> None:
        self.n, self.mean, self.m2 = 0, 0.0, 0.0

    def add(self, x: np.ndarray) -> None:
        x = np.asarray(x, float).ravel()
        x = x[~np.isnan(x)]
        if not len(x):
            return
        n, mean = len(x), float(x.mean())
        m2 = float(((x - mean) ** 2).sum())
        total = self.n + n
        delta = mean - self.mean
        self.mean += delta * n / total
        self.m2 += m2 + delta * delta * self.n * n / total
        self.n = total

    @property
    def sd(self) -> float:
        """The sample standard deviation (``ddof=1``); 0 for fewer than two values."""
        return float(np.sqrt(self.m2 / (self.n - 1))) if self.n > 1 else 0.0


def run_frozen(
    scene: Scene,
    experiment: Experiment,
    weights: np.ndarray,
    episodes: int,
    seed: int,
    runner: ChunkRunner,
    on_chunk: Callable[[EpisodeBatch, LearnerState], None],
) -> None:
    """``episodes`` stochastic episodes at fixed ``weights`` (``epsilon = 0``), ``on_chunk`` after each chunk."""
    b = np.asarray(weights, float).copy()
    if b.ndim == 1 and scene.n_cells > 1:
        b = start_field(b, scene.cells)  # global weights on a field's scene: every cell the same
    update = {"learning": experiment.learning.model_copy(update={"epsilon": 0.0, "batch": 1, "baseline": 0})}
    if b.ndim == 1:
        update["objective"] = experiment.objective.model_copy(update={"weights": tuple(float(w) for w in b)})
    frozen = experiment.model_copy(update=update)
    state = LearnerState(b=b, rng=np.random.default_rng(seed), grad=np.zeros(b.shape))
    run(scene, frozen, state, episodes, runner=runner, on_chunk=on_chunk)


def episodes_at(
    scene: Scene,
    experiment: Experiment,
    weights: np.ndarray,
    episodes: int,
    seed: int,
    runner: ChunkRunner = reference_chunk,
) -> dict[str, np.ndarray]:
    """``episodes`` stochastic episodes at fixed ``weights``, one row each.

    Keys: R, R_time, R_dist, min_clearance, steps, arrived, collided (any step
    collided), eligibility (n, 3). ``runner``: a chunk runner for ``scene``
    (``learn.runner.runner_for``), or the NumPy reference.
    """
    names = ("R", "R_time", "R_dist", "min_clearance", "steps", "arrived", "eligibility")
    cols: dict[str, list[np.ndarray]] = {k: [] for k in (*names, "collided")}

    def collect(batch: EpisodeBatch, _state: LearnerState) -> None:
        n = batch.n
        for k in names:
            cols[k].append(getattr(batch, k)[:n].copy())
        cols["collided"].append(batch.collided[:n].any(axis=1))

    run_frozen(scene, experiment, weights, episodes, seed, runner, collect)
    return {k: np.concatenate(v) for k, v in cols.items()}


def stochastic(
    scene: Scene,
    experiment: Experiment,
    weights: np.ndarray,
    episodes: int,
    seed: int,
    runner: ChunkRunner = reference_chunk,
) -> dict:
    """Mean and spread of R, R_time, R_dist, min clearance, collision and arrival rates over ``episodes``,
    accumulated chunk by chunk (the episodes of :func:`episodes_at`, none of them kept)."""
    keys = ("R", "R_time", "R_dist", "min_clearance")
    m = {k: Moments() for k in (*keys, "collided", "arrived", "arrival_time")}

    def add(batch: EpisodeBatch, _state: LearnerState) -> None:
        n = batch.n
        for k in keys:
            m[k].add(getattr(batch, k)[:n])
        arrived = batch.arrived[:n]
        m["collided"].add(batch.collided[:n].any(axis=1))
        m["arrived"].add(arrived)
        m["arrival_time"].add(batch.steps[:n][arrived])

    run_frozen(scene, experiment, weights, episodes, seed, runner, add)
    out = {"episodes": m["R"].n, "seed": seed, "weights": np.asarray(weights, float).tolist()}
    for k in keys:
        out[k] = {"mean": m[k].mean, "sd": m[k].sd}
    out["collision_rate"] = m["collided"].mean
    out["arrival_rate"] = m["arrived"].mean
    out["mean_arrival_time"] = m["arrival_time"].mean if m["arrival_time"].n else None
    return out


def describe(ep: Episode) -> dict:
    """The deterministic path's outcome, JSON-ready."""
    return {
        "arrived": ep.arrived,
        "arrival_time": ep.arrival_time,
        "collision_steps": list(ep.collision_steps),
        "min_clearance": ep.min_clearance,
        "R": ep.R,
        "R_time": ep.R_time,
        "R_dist": ep.R_dist,
    }
