"""The episode reward of Sect. 4.1: ``R = c1 * R_time + c2 * R_dist``.

Each part is an achievement function (the paper's Fig. 2, lost): a trapezoid
in ``[0, 10]`` over the arrival time and over the path's minimum clearance.
"""

from __future__ import annotations

from pathplan_cli.config import Achievement, Reward


def achievement(x: float, a: Achievement) -> float:
    """``A(x; alpha, beta, gamma, delta)``: 0 below alpha, rising to 10 at beta,
    10 on ``[beta, gamma]``, falling to 0 at delta, 0 beyond.

    Where ``alpha == beta`` it starts at 10; where ``gamma == delta`` it drops
    to 0 just after ``delta``.
    """
    if x < a.alpha:
        return 0.0
    if x < a.beta:
        return 10.0 * (x - a.alpha) / (a.beta - a.alpha)
    if x <= a.gamma:
        return 10.0
    if x < a.delta:
        return 10.0 * (a.delta - x) / (a.delta - a.gamma)
    return 0.0


def episode_reward(arrival_time: int | None, min_clearance: float, r: Reward) -> tuple[float, float, float]:
    """``(R, R_time, R_dist)``; a timeout (``arrival_time is None``) scores ``R_time = 0``."""
    r_time = 0.0 if arrival_time is None else achievement(float(arrival_time), r.time)
    r_dist = achievement(float(min_clearance), r.dist)
    return r.c1 * r_time + r.c2 * r_dist, r_time, r_dist
