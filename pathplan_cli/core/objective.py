"""The objective ``E_v`` of Eq. (1)-(5), for all K candidates at once.

The objective is a stack of terms, one column each: ``E`` is ``(K, n_terms)``
and ``E_v = E @ b`` (Eq. 1). A new term (robot-robot attraction or repulsion,
Sect. 5) is one more column; position-dependent weights ``b_k(x, y)``
(Sect. 4.3) change only which ``b`` is multiplied in, since the eligibility
(Eq. 14) is taken per column either way.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pathplan_cli.config import Experiment, World, check_together
from pathplan_cli.config.limits import check_batch
from pathplan_cli.core.candidates import candidate_set
from pathplan_cli.core.field import cell_of
from pathplan_cli.core.geometry import Geometry
from pathplan_cli.core.records import EpisodeBatch

TERMS = ("goal", "smth", "clsn")
"""Column names of the term matrix: E_goal (Eq. 2), E_smth (Eq. 4), E_clsn (Eq. 5)."""


def goal_term(r: np.ndarray, r_next: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """Eq. (2)-(3): ``sgn(G) * G^2`` with ``G = |goal - r'| - |goal - r|``. ``r_next``: (K, 2)."""
    g = np.hypot(*(goal - r_next).T) - np.hypot(*(goal - r))
    return np.sign(g) * g * g


def smoothness_term(v: np.ndarray, v_prev: np.ndarray) -> np.ndarray:
    """Eq. (4): ``|v - v_{t-1}|^2``. ``v``: (K, 2)."""
    d = v - v_prev
    return d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1]


def collision_term(dist_next: np.ndarray, D_clsn: float, L: float) -> np.ndarray:
    """Eq. (5) with its minus signs restored (``docs/model.md``): ``D_clsn`` at ``Dist = 0``,
    ``-Dist^2`` within ``L``, ``-L^2`` beyond."""
    return np.where(dist_next <= 0.0, D_clsn, -(np.minimum(dist_next, L) ** 2))


@dataclass(frozen=True)
class Scene:
    """Everything fixed for one episode: geometry, goal, candidates, constants.

    ``candidates``: (K, 2) [world units / step]; ``goal``, ``start``, ``v0``: (2,).
    """

    geometry: Geometry
    candidates: np.ndarray
    start: np.ndarray
    goal: np.ndarray
    v0: np.ndarray
    goal_radius: float
    max_steps: int
    D_clsn: float
    L: float
    cells: tuple[int, int] = (1, 1)
    """The weight field's ``(nx, ny)`` (:mod:`pathplan_cli.core.field`); ``(1, 1)``: global weights."""

    @classmethod
    def build(cls, world: World, experiment: Experiment) -> Scene:
        # The one place that sees both files: a batch of episodes is held in memory.
        check_batch(experiment.learning.batch, world.max_steps)
        check_together(world, experiment, world.name, "the experiment")
        return cls(
            geometry=Geometry.from_world(world),
            candidates=candidate_set(world.candidates.v_max, world.candidates.step),
            start=np.array(world.start, dtype=float),
            goal=np.array(world.goal, dtype=float),
            v0=np.array(world.initial_velocity, dtype=float),
            goal_radius=float(world.goal_radius),
            max_steps=int(world.max_steps),
            D_clsn=float(experiment.objective.D_clsn),
            L=float(experiment.objective.L),
            cells=field_cells(experiment),
        )

    @property
    def draws(self) -> int:
        """Uniforms one episode reads: one per step (section 8)."""
        return self.max_steps

    def new_batch(self, capacity: int) -> EpisodeBatch:
        """An empty record of ``capacity`` episodes of this scene."""
        return EpisodeBatch.empty(capacity, self.max_steps)

    @property
    def n_cells(self) -> int:
        return self.cells[0] * self.cells[1]

    def cell(self, r: np.ndarray) -> int:
        """The weight-field cell ``c`` of position ``r`` (2,)."""
        return cell_of(float(r[0]), float(r[1]), self.geometry.width, self.geometry.height, *self.cells)

    def terms(self, r: np.ndarray, v_prev: np.ndarray) -> np.ndarray:
        """``(K, 3)`` term matrix at position ``r`` after velocity ``v_prev``."""
        v = self.candidates
        r_next = r + v
        return np.stack(
            [
                goal_term(r, r_next, self.goal),
                smoothness_term(v, v_prev),
                collision_term(self.geometry.dist(r_next), self.D_clsn, self.L),
            ],
            axis=1,
        )


def field_cells(experiment: Experiment) -> tuple[int, int]:
    """``objective.weight_field.cells``, or ``(1, 1)`` for the paper's global weights (and for a
    team's per-robot weights, whose cells are the robots, not places)."""
    f = experiment.objective.weight_field
    return (1, 1) if f is None or f.kind == "robot" else (int(f.cells[0]), int(f.cells[1]))


def energy(E: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Eq. (1): ``E_v = b1 E_goal + b2 E_smth + b3 E_clsn`` for every candidate, plus
    ``b_k E_k`` of any interaction column ``k >= 3`` (section 13), added in column order."""
    e_v = E[:, 0] * b[0] + E[:, 1] * b[1] + E[:, 2] * b[2]
    for k in range(3, E.shape[1]):
        e_v = e_v + E[:, k] * b[k]
    return e_v
