"""The compiled reward, update and weight selector, mirroring :func:`pathplan_cli.core.reward.episode_reward`,
:func:`pathplan_cli.learn.reinforce.apply_update` and :meth:`pathplan_cli.core.team.TeamScene.rows`."""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True, nogil=True)
def cell_1d(x, side, n):
    """:func:`pathplan_cli.core.field.cell_1d`: ``floor(x * n / side)`` clamped to ``[0, n - 1]``."""
    i = int(math.floor(x * n / side))
    return min(max(i, 0), n - 1)


@njit(cache=True, nogil=True)
def weight_row(sel, i, x, y):
    """The row of the flat weights ``(robot rows * cells, terms)`` that robot ``i`` at ``(x, y)`` plans
    with: its own row if ``sel.per_robot``, and the step field's cell of ``(x, y)`` (Sect. 4.3)."""
    row = i if sel.per_robot else 0
    if sel.nx * sel.ny == 1:
        return row
    return row * sel.nx * sel.ny + cell_1d(x, sel.W, sel.nx) * sel.ny + cell_1d(y, sel.H, sel.ny)


@njit(cache=True, nogil=True)
def achievement(x, alpha, beta, gamma, delta):
    """Scalar :func:`pathplan_cli.core.reward.achievement`."""
    if x < alpha:
        return 0.0
    if x < beta:
        return 10.0 * (x - alpha) / (beta - alpha)
    if x <= gamma:
        return 10.0
    if x < delta:
        return 10.0 * (delta - x) / (delta - gamma)
    return 0.0


@njit(cache=True, nogil=True)
def reward(params, steps, arrived, clearance):
    """``(R, R_time, R_dist)`` of :func:`pathplan_cli.core.reward.episode_reward` (Sect. 4.1)."""
    r_time = (
        achievement(float(steps), params.time_alpha, params.time_beta, params.time_gamma, params.time_delta)
        if arrived
        else 0.0
    )
    r_dist = achievement(clearance, params.dist_alpha, params.dist_beta, params.dist_gamma, params.dist_delta)
    return params.c1 * r_time + params.c2 * r_dist, r_time, r_dist


@njit(cache=True, nogil=True)
def update(learning, b, grad, counters, R, el):
    """:func:`pathplan_cli.learn.reinforce.apply_update`: accumulate ``(R - Rbar) e`` row by row (``el``
    shaped like ``b``: each weight row's eligibility) and apply Eq. (16) at the end of a batch;
    mutates ``b``, ``grad`` and ``counters = (episode, baseline)``."""
    episode = int(counters[0])
    baseline = counters[1]
    adv = R
    if learning.baseline > 0:
        adv = R - baseline
        rate = max(1.0 / (episode + 1), 1.0 / learning.baseline)
        baseline += rate * (R - baseline)
    rows, nt = b.shape
    for r in range(rows):
        for k in range(nt):
            grad[r, k] += adv * el[r, k]
    episode += 1
    if episode % learning.batch == 0:
        for r in range(rows):
            for k in range(nt):
                b[r, k] += learning.epsilon * grad[r, k]  # Eq. (16)
                grad[r, k] = 0.0
                if learning.clip:
                    b[r, k] = max(b[r, k], 0.0)
    counters[0] = episode
    counters[1] = baseline
