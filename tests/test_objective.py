"""The candidate set and the objective terms of Eq. (1)-(5), on hand-computed cases."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import make_world

from pathplan_cli.config import Experiment
from pathplan_cli.core.candidates import candidate_set
from pathplan_cli.core.objective import Scene, collision_term, energy, goal_term, smoothness_term


# ------------------------------------------------------------------ candidates
def test_candidate_set_size_for_paper_defaults():
    # lattice points (i, j) with i^2 + j^2 <= 225, counted row by row by hand
    expected = sum(2 * math.isqrt(225 - i * i) + 1 for i in range(-15, 16))
    assert expected == 709
    assert len(candidate_set(15, 1)) == 709


def test_candidate_set_order_norms_and_zero():
    v = candidate_set(15, 1)
    assert v.shape == (709, 2)
    order = np.lexsort((v[:, 1], v[:, 0]))  # vx ascending, then vy ascending
    assert (order == np.arange(len(v))).all()
    assert len({tuple(x) for x in v.tolist()}) == len(v)  # no duplicates
    assert (np.hypot(v[:, 0], v[:, 1]) <= 15 + 1e-12).all()
    assert ((v == 0).all(axis=1)).sum() == 1
    assert v[0].tolist() == [-15, 0] and v[-1].tolist() == [15, 0]
    # the boundary points of the disc are in: (9, 12) has norm exactly 15
    assert [9, 12] in v.tolist() and [-12, -9] in v.tolist()
    assert [11, 11] not in v.tolist()  # norm 15.56


def test_candidate_set_small_and_fractional_steps():
    assert candidate_set(1, 1).tolist() == [[-1, 0], [0, -1], [0, 0], [0, 1], [1, 0]]
    v = candidate_set(1, 0.5)
    assert len(v) == 13  # (i, j) with i^2 + j^2 <= 4
    assert np.allclose(v % 0.5, 0) and (np.hypot(*v.T) <= 1 + 1e-12).all()
    assert candidate_set(0.5, 1).tolist() == [[0, 0]]  # only standing still


# ---------------------------------------------------------------------- E_goal
def test_goal_term_approaching_receding_and_level():
    r = np.array([0.0, 0.0])
    goal = np.array([6.0, 8.0])  # |goal - r| = 10
    v = np.array([[3.0, 4.0], [-3.0, -4.0], [-2.0, 14.0], [0.0, 0.0], [1.0, 0.0]])
    e = goal_term(r, r + v, goal)
    assert e[0] == pytest.approx(-25.0)  # 10 -> 5: G = -5
    assert e[1] == pytest.approx(25.0)  # 10 -> 15: G = +5
    assert e[2] == pytest.approx(0.0, abs=1e-12)  # |(8, -6)| = 10: G = 0
    assert e[3] == 0.0  # standing still
    g = math.sqrt(89) - 10  # |(5, 8)| - 10 < 0
    assert e[4] == pytest.approx(-(g * g))


def test_goal_term_sign_follows_g():
    rng = np.random.default_rng(3)
    r = rng.uniform(0, 100, 2)
    goal = rng.uniform(0, 100, 2)
    r_next = r + rng.uniform(-15, 15, (200, 2))
    g = np.hypot(*(goal - r_next).T) - np.hypot(*(goal - r))
    e = goal_term(r, r_next, goal)
    assert np.allclose(np.abs(e), g * g)
    assert (np.sign(e) == np.sign(g)).all()


# ---------------------------------------------------------------------- E_smth
def test_smoothness_term():
    v = np.array([[3.0, 4.0], [1.0, -2.0], [0.0, 0.0]])
    e = smoothness_term(v, np.array([1.0, -2.0]))
    assert e.tolist() == [40.0, 0.0, 5.0]  # (2,6): 40; same: 0; (-1,2): 5


# ---------------------------------------------------------------------- E_clsn
def test_collision_term_three_branches():
    d = np.array([0.0, 1e-9, 3.0, 14.9, 15.0, 20.0, 1e6])
    e = collision_term(d, 100_000.0, 15.0)
    assert e[0] == 100_000.0  # Dist = 0 -> D_clsn
    assert e[1] == pytest.approx(-1e-18)  # just clear: not D_clsn
    assert e[2] == -9.0  # 0 < Dist < L -> -Dist^2
    assert e[3] == pytest.approx(-(14.9**2))
    assert e[4] == -225.0  # Dist >= L -> -L^2
    assert e[5] == -225.0
    assert e[6] == -225.0


def test_collision_term_is_continuous_at_L_and_uses_its_constants():
    e = collision_term(np.array([0.0, 2.0, 2.0 - 1e-9, 10.0]), 7.0, 2.0)
    assert e.tolist()[0] == 7.0
    assert e[1] == -4.0 and e[3] == -4.0
    assert e[2] == pytest.approx(-4.0)


# ------------------------------------------------------------------------- E_v
def test_energy_is_weighted_sum():
    E = np.array([[-25.0, 40.0, -225.0], [25.0, 0.0, 100_000.0], [0.0, 5.0, -9.0]])
    b = np.array([1.0, 2.0, 0.5])
    # by hand: -25 + 80 - 112.5; 25 + 0 + 50000; 0 + 10 - 4.5
    assert energy(E, b).tolist() == [-57.5, 50_025.0, 5.5]
    assert np.allclose(energy(E, b), E @ b)


# ------------------------------------------------------------------ Scene.terms
def _index(cands: np.ndarray, v) -> int:
    return int(np.flatnonzero((cands == np.asarray(v, float)).all(axis=1))[0])


def test_scene_terms_by_hand():
    world = make_world(
        start=[50, 50],
        goal=[80, 90],
        obstacles=[{"type": "rectangle", "min": [40, 40], "max": [45, 60]}],
    )
    scene = Scene.build(world, Experiment())
    assert scene.candidates.shape == (709, 3 - 1)
    r = np.array([50.0, 50.0])
    E = scene.terms(r, np.array([1.0, 0.0]))
    assert E.shape == (709, 3)
    c = scene.candidates
    # (3, 4): |goal - r| = 50 -> |(27, 36)| = 45, G = -5; |(2, 4)|^2 = 20; (53, 54) is 8 right of the box
    assert E[_index(c, (3, 4))].tolist() == pytest.approx([-25.0, 20.0, -64.0])
    # (15, 0): r' = (65, 50) is 20 from the box, 35 from the walls -> -L^2
    g = math.hypot(15, 40) - 50
    assert E[_index(c, (15, 0))].tolist() == pytest.approx([g * abs(g), 196.0, -225.0])
    # (-3, 0): r' = (47, 50) is 2 right of the rectangle; |(33, 40)| - 50; |(-4, 0)|^2 = 16
    g = math.hypot(33, 40) - 50
    assert E[_index(c, (-3, 0))].tolist() == pytest.approx([g * abs(g), 16.0, -4.0])
    # (-7, 0): r' = (43, 50) is inside the rectangle -> D_clsn
    assert E[_index(c, (-7, 0))][2] == 100_000.0
    # (-5, 0): r' = (45, 50) is on its edge -> D_clsn
    assert E[_index(c, (-5, 0))][2] == 100_000.0
    # (0, 0): standing still; G = 0; |v_prev|^2 = 1; Dist(50, 50) = 5
    assert E[_index(c, (0, 0))].tolist() == pytest.approx([0.0, 1.0, -25.0])


def test_step_at_goal_from_rest_ties_with_standing_still():
    """docs/model.md: with b1 = b2 and v_prev = 0, E_goal + E_smth = -|v|^2 + |v|^2 = 0."""
    world = make_world(start=[50, 50], goal=[50 + 60, 50 + 80], arena={"width": 200, "height": 200})
    scene = Scene.build(world, Experiment())
    E = scene.terms(scene.start, np.zeros(2))
    for v in [(0, 0), (3, 4), (6, 8), (9, 12)]:
        row = E[_index(scene.candidates, v)]
        assert row[0] + row[1] == pytest.approx(0.0, abs=1e-9)
        assert row[0] == pytest.approx(-(v[0] ** 2 + v[1] ** 2))


def test_scene_build_takes_constants_from_world_and_experiment():
    world = make_world(initial_velocity=[1, -1], goal_radius=3, max_steps=7, candidates={"v_max": 2, "step": 1})
    exp = Experiment.model_validate({"objective": {"D_clsn": 5, "L": 3}})
    s = Scene.build(world, exp)
    assert s.v0.tolist() == [1, -1] and s.goal_radius == 3 and s.max_steps == 7
    assert s.D_clsn == 5 and s.L == 3 and len(s.candidates) == 13
    assert s.start.tolist() == [20, 20] and s.goal.tolist() == [80, 80]
