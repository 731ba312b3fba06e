"""Eq. (7): the Boltzmann policy and its sampler; Eq. (14)-(15): the eligibility."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import make_world

from pathplan_cli.config import Experiment
from pathplan_cli.core.objective import Scene, energy
from pathplan_cli.core.policy import argmin, boltzmann, boltzmann_weights, eligibility, sample


# --------------------------------------------------------------------- softmax
def test_boltzmann_matches_direct_computation():
    e = np.array([1.0, 2.0, 3.0, -0.5, 2.0])
    for T in (0.5, 1.0, 5.0, 40.0):
        direct = np.array([math.exp(-x / T) for x in e])
        direct /= direct.sum()
        p = boltzmann(e, T)
        assert p.sum() == pytest.approx(1.0, abs=1e-15)
        assert np.allclose(p, direct, rtol=1e-13, atol=0)


def test_boltzmann_two_candidates_by_hand():
    # pi(a) / pi(b) = exp(-(E_a - E_b) / T): with a gap of T ln 3, the odds are 3 : 1
    T = 5.0
    p = boltzmann(np.array([10.0, 10.0 + T * math.log(3)]), T)
    assert p.tolist() == pytest.approx([0.75, 0.25])


def test_boltzmann_is_shift_invariant():
    e = np.array([3.0, -1.0, 0.5, 7.0])
    assert np.allclose(boltzmann(e, 2.0), boltzmann(e + 1e6, 2.0), rtol=1e-9)


@pytest.mark.parametrize("T", [5.0, 1.0, 1e-3, 1e-6])
def test_boltzmann_stable_for_large_spans_and_small_T(T):
    rng = np.random.default_rng(7)
    e = np.concatenate([rng.uniform(-225, 900, 50), [100_000.0, -100_000.0, 1e5 + 900]])
    # no overflow, no invalid, no division by zero (underflow to 0 is the intended result)
    with np.errstate(over="raise", invalid="raise", divide="raise", under="ignore"):
        w = boltzmann_weights(e, T)
        p = boltzmann(e, T)
    assert np.isfinite(p).all() and np.isfinite(w).all()
    assert p.sum() == pytest.approx(1.0, abs=1e-12)
    assert w.max() == 1.0 and w[np.argmin(e)] == 1.0
    assert ((0 <= w) & (w <= 1)).all()


def test_boltzmann_zero_temperature_limit_is_argmin():
    e = np.array([4.0, 2.0, 3.0, 2.5, 9.0])
    for T in (1e-2, 1e-4, 1e-6):
        p = boltzmann(e, T)
        assert p[1] == pytest.approx(1.0, abs=1e-15)
        assert p.argmax() == argmin(e) == 1
    # and the mass concentrates monotonically as T falls
    masses = [boltzmann(e, T)[1] for T in (10.0, 3.0, 1.0, 0.3, 0.1)]
    assert all(a < b for a, b in zip(masses, masses[1:], strict=False))


def test_argmin_ties_go_to_the_first_candidate():
    assert argmin(np.array([3.0, 1.0, 2.0, 1.0, 1.0])) == 1
    assert argmin(np.array([0.0, 0.0])) == 0
    assert argmin(np.array([5.0, -np.inf, -np.inf])) == 1
    # tied candidates share the mass equally at any temperature
    p = boltzmann(np.array([1.0, 0.0, 0.0, 2.0]), 1e-6)
    assert p.tolist() == pytest.approx([0.0, 0.5, 0.5, 0.0])


# --------------------------------------------------------------------- sampler
def test_sample_follows_cdf_at_the_boundaries():
    w = np.array([1.0, 1.0, 2.0])  # CDF 0.25, 0.5, 1.0, exact in binary
    below = np.nextafter
    assert sample(w, 0.0) == 0
    assert sample(w, below(0.25, 0.0)) == 0
    assert sample(w, 0.25) == 1  # [0.25, 0.5) -> 1
    assert sample(w, below(0.5, 0.0)) == 1
    assert sample(w, 0.5) == 2  # [0.5, 1) -> 2
    assert sample(w, below(1.0, 0.0)) == 2
    # unnormalised weights give the same draws as normalised ones
    for u in (0.0, 0.2, 0.25, 0.49, 0.5, 0.9):
        assert sample(w * 8.0, u) == sample(w / w.sum(), u)


def test_sample_never_picks_a_zero_weight():
    w = np.array([0.0, 1.0, 0.0, 0.0, 3.0, 0.0])
    assert sample(w, 0.0) == 1
    assert sample(w, 0.25) == 4
    assert sample(w, np.nextafter(1.0, 0.0)) == 4
    us = np.random.default_rng(0).random(2000)
    assert {sample(w, u) for u in us} == {1, 4}
    # a single candidate with all the mass (the T -> 0 case)
    assert {sample(np.array([0.0, 0.0, 1.0]), u) for u in us[:50]} == {2}


def test_sample_frequencies_match_probabilities():
    p = boltzmann(np.array([0.0, 1.0, 2.0, 0.5, 3.0]), 1.0)
    w = boltzmann_weights(np.array([0.0, 1.0, 2.0, 0.5, 3.0]), 1.0)
    n = 40_000
    us = np.random.default_rng(2024).random(n)
    counts = np.bincount([sample(w, u) for u in us], minlength=len(p))
    freq = counts / n
    sigma = np.sqrt(p * (1 - p) / n)
    assert (np.abs(freq - p) < 5 * sigma).all(), (freq, p)
    # chi-square with 4 degrees of freedom: P(chi2 > 18.5) < 0.001
    chi2 = ((counts - n * p) ** 2 / (n * p)).sum()
    assert chi2 < 18.5


# ----------------------------------------------------------------- eligibility
def _log_pi(E: np.ndarray, b: np.ndarray, i: int, T: float) -> float:
    """ln pi(v_i) by a log-sum-exp written out independently of the module."""
    x = -(E @ b) / T
    m = x.max()
    return float(x[i] - (m + math.log(np.exp(x - m).sum())))


def _central_difference(E, b, i, T, h):
    fd = np.empty(3)
    for k in range(3):
        bp, bm = b.copy(), b.copy()
        bp[k] += h
        bm[k] -= h
        fd[k] = (_log_pi(E, bp, i, T) - _log_pi(E, bm, i, T)) / (2 * h)
    return fd


def test_eligibility_is_gradient_of_log_pi_random_states():
    rng = np.random.default_rng(11)
    for _ in range(40):
        K = int(rng.integers(2, 60))
        E = np.column_stack(
            [
                rng.uniform(-225, 225, K),  # E_goal
                rng.uniform(0, 900, K),  # E_smth
                rng.uniform(-225, 0, K),  # E_clsn (clear candidates)
            ]
        )
        b = rng.uniform(0.2, 2.0, 3)
        T = float(rng.uniform(1.0, 500.0))
        i = int(rng.integers(K))
        p = boltzmann(energy(E, b), T)
        e = eligibility(E, p, i, T)
        fd = _central_difference(E, b, i, T, h=1e-5)
        assert np.all(np.abs(e - fd) <= 1e-6 * np.abs(fd) + 1e-10), (e, fd)


def test_eligibility_is_gradient_of_log_pi_in_a_world():
    """Real term matrices (709 candidates, D_clsn = 1e5 on blocked ones) at T = 5."""
    world = make_world(
        start=[30, 30],
        goal=[85, 80],
        obstacles=[
            {"type": "rectangle", "min": [40, 25], "max": [50, 45]},
            {"type": "circle", "center": [25, 45], "radius": 6},
        ],
    )
    scene = Scene.build(world, Experiment())
    rng = np.random.default_rng(5)
    T = 5.0
    for r, v_prev in [((30, 30), (0, 0)), ((35, 38), (3, -2)), ((28, 32), (-5, 5))]:
        E = scene.terms(np.array(r, float), np.array(v_prev, float))
        assert (E[:, 2] == 1e5).any()  # some candidates hit an obstacle
        b = rng.uniform(0.5, 1.5, 3)
        p = boltzmann(energy(E, b), T)
        # the chosen candidate must have non-negligible probability for ln pi to be smooth
        for i in [int(np.argmax(p)), int(rng.choice(len(p), p=p))]:
            e = eligibility(E, p, i, T)
            fd = _central_difference(E, b, i, T, h=1e-6)
            assert np.all(np.abs(e - fd) <= 1e-6 * np.abs(fd) + 1e-8), (e, fd)


def test_eligibility_expectation_is_zero():
    """sum_v pi(v) e(v) = 0: the score function has mean zero (Eq. 15)."""
    rng = np.random.default_rng(1)
    E = rng.normal(0, 30, (25, 3))
    T = 5.0
    p = boltzmann(energy(E, np.ones(3)), T)
    mean = sum(p[i] * eligibility(E, p, i, T) for i in range(len(p)))
    assert np.allclose(mean, 0, atol=1e-12)
    # by hand, two candidates: e(v0) = -(E0 - <E>)/T
    E2 = np.array([[1.0, 0.0, 0.0], [3.0, 0.0, 0.0]])
    p2 = np.array([0.75, 0.25])
    assert eligibility(E2, p2, 0, 2.0).tolist() == pytest.approx([-(1.0 - 1.5) / 2, 0.0, 0.0])
