"""Sect. 4.1: achievement functions and the episode reward, at and between break points."""

from __future__ import annotations

import pytest

from pathplan_cli.config import Achievement, Reward
from pathplan_cli.core.reward import achievement, episode_reward

TIME = Achievement(alpha=0, beta=0, gamma=20, delta=50)
DIST = Achievement(alpha=0, beta=15, gamma=2000, delta=2000)


@pytest.mark.parametrize(
    "x, expected",
    [
        (-1, 0.0),  # below alpha
        (0, 10.0),  # alpha = beta: starts at 10
        (5, 10.0),
        (20, 10.0),  # gamma: still 10
        (26, 8.0),  # 10 * (50 - 26) / 30
        (35, 5.0),  # halfway down
        (49, 10 / 30),
        (50, 0.0),  # delta
        (51, 0.0),
        (1000, 0.0),
    ],
)
def test_time_achievement(x, expected):
    assert achievement(x, TIME) == pytest.approx(expected)


@pytest.mark.parametrize(
    "x, expected",
    [
        (-1, 0.0),
        (0, 0.0),  # alpha: touching an obstacle scores 0
        (1.5, 1.0),  # rising: 10 * 1.5 / 15
        (7.5, 5.0),
        (12, 8.0),
        (15, 10.0),  # beta
        (100, 10.0),
        (2000, 10.0),  # gamma = delta: 10 up to and including delta
        (2000.5, 0.0),  # and 0 just after
    ],
)
def test_dist_achievement(x, expected):
    assert achievement(x, DIST) == pytest.approx(expected)


def test_general_trapezoid_is_continuous_at_break_points():
    a = Achievement(alpha=2, beta=6, gamma=10, delta=18)
    assert [achievement(x, a) for x in (1, 2, 4, 6, 8, 10, 14, 18, 20)] == pytest.approx([0, 0, 5, 10, 10, 10, 5, 0, 0])
    eps = 1e-9
    for x in (2, 6, 10, 18):
        assert achievement(x - eps, a) == pytest.approx(achievement(x + eps, a), abs=1e-7)
    for x in [i * 0.37 for i in range(-10, 70)]:
        assert 0.0 <= achievement(x, a) <= 10.0


def test_episode_reward_paper_defaults():
    r = Reward()
    assert (r.c1, r.c2) == (0.5, 0.5)
    assert r.time == TIME and r.dist == DIST
    # arrival at 35 (A_time = 5) with clearance 12 (A_dist = 8): R = 0.5*5 + 0.5*8
    assert episode_reward(35, 12.0, r) == pytest.approx((6.5, 5.0, 8.0))
    # fast and safe: the maximum
    assert episode_reward(10, 20.0, r) == pytest.approx((10.0, 10.0, 10.0))
    # a collision (clearance 0) loses R_dist entirely
    assert episode_reward(10, 0.0, r) == pytest.approx((5.0, 10.0, 0.0))


def test_episode_reward_timeout_scores_zero_time():
    r = Reward()
    R, r_time, r_dist = episode_reward(None, 7.5, r)
    assert r_time == 0.0
    assert r_dist == pytest.approx(5.0)
    assert R == pytest.approx(2.5)


def test_episode_reward_weights_c1_c2():
    r = Reward(c1=0.2, c2=1.0)
    assert episode_reward(26, 1.5, r) == pytest.approx((0.2 * 8 + 1.0 * 1.0, 8.0, 1.0))
