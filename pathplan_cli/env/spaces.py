"""What robot ``i`` of a team sees: its observation space and observation (``docs/gym.md``).

``8 + K`` fields of its own (the one-robot observation), then 5 for each other robot ``j``
in the world's order: ``r_j - r_i`` (2), ``v_{j,t-1}`` (2), arrived (0 or 1). A team of one
has no others, so its observation is the one-robot one.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from pathplan_cli.core.team_walk import TeamWalk

OWN = 8
"""Fields before the per-candidate ``Dist`` field."""
OTHER = 5
"""Fields per other robot."""


def observation_space(team, i: int) -> gym.spaces.Box:
    """Robot ``i``'s ``Box(8 + K + 5 (R - 1),)`` of ``team`` (a ``TeamScene``), float32."""
    s = team.robots[i]
    K, S = len(s.candidates), s.max_steps
    step = float(np.abs(s.candidates).max())
    reach = S * step + 1.0  # +1: margin for float32 rounding
    vmax = max([step, *(float(np.abs(r.v0).max()) for r in team.robots)]) + 1.0
    dmax = min(s.geometry.width, s.geometry.height) / 2 + 1.0
    lo = [s.start - reach, [-vmax, -vmax], s.goal - s.start - reach, [0.0, 0.0], np.zeros(K)]
    hi = [s.start + reach, [vmax, vmax], s.goal - s.start + reach, [S, dmax], np.full(K, s.L)]
    for j in others(team, i):
        gap = team.robots[j].start - s.start
        lo.append([*(gap - 2 * reach), -vmax, -vmax, 0.0])
        hi.append([*(gap + 2 * reach), vmax, vmax, 1.0])
    return gym.spaces.Box(
        np.concatenate(lo).astype(np.float32), np.concatenate(hi).astype(np.float32), dtype=np.float32
    )


def observation(tw: TeamWalk, i: int, E: np.ndarray) -> np.ndarray:
    """Robot ``i``'s observation at ``tw``'s state; ``E`` its term matrix there (``tw.terms(i)``)."""
    w, s = tw.walks[i], tw.team.robots[i]
    if s.D_clsn > 0:  # E_clsn = -min(Dist, L)^2, or D_clsn > 0 at Dist = 0: invert it, not compute Dist twice
        seen = np.where(E[:, 2] > 0, 0.0, np.sqrt(np.maximum(-E[:, 2], 0.0)))
    else:
        seen = np.minimum(s.geometry.dist(w.r + s.candidates), s.L)
    parts = [[*w.r, *w.v_prev, *(s.goal - w.r), w.t, tw.clearance(i)], seen]
    for j in others(tw.team, i):
        o = tw.walks[j]
        parts.append([*(o.r - w.r), *o.v_prev, float(o.arrival is not None)])
    return np.concatenate(parts).astype(np.float32)


def others(team, i: int) -> list[int]:
    return [j for j in range(team.size) if j != i]
