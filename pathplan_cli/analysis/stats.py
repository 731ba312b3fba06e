"""Statistics over per-episode values: window means, the expected REINFORCE update."""

from __future__ import annotations

import numpy as np


def window_means(values: np.ndarray, window: int) -> tuple[np.ndarray, np.ndarray]:
    """Means of consecutive windows of ``window`` values -> (centres [episode position], means).
    A last partial window is kept if at least half full."""
    v = np.asarray(values, dtype=float)
    w = max(1, int(window))
    n_full = len(v) // w
    means = [v[: n_full * w].reshape(n_full, w).mean(axis=1)] if n_full else []
    centres = [np.arange(n_full) * w + (w - 1) / 2] if n_full else []
    rest = len(v) - n_full * w
    if rest and (rest * 2 >= w or n_full == 0):
        means.append(np.array([v[n_full * w :].mean()]))
        centres.append(np.array([n_full * w + (rest - 1) / 2]))
    if not means:
        return np.zeros(0), np.zeros(0)
    return np.concatenate(centres), np.concatenate(means)


def expected_update(R: np.ndarray, eligibility: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean over episodes at fixed b of ``R * sum_t e_k(t)``, the expected update per episode
    divided by epsilon (Eq. 16), and its standard error. R (n,), eligibility (n, 3)."""
    x = np.asarray(R, dtype=float)[:, None] * np.asarray(eligibility, dtype=float)
    return x.mean(axis=0), x.std(axis=0) / np.sqrt(len(x))
