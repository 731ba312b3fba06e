"""Action choice (Eq. 7) and the characteristic eligibility (Eq. 14-15).

``pi(v) = exp(-E_v(v)/T) / sum_v' exp(-E_v(v')/T)``, computed after
subtracting ``min E_v`` so that spans of 1e5 and ``T`` down to 1e-6 neither
overflow nor give NaN: every exponent is <= 0 and the minimum's is exactly 0.
"""

from __future__ import annotations

import numpy as np


def argmin(e_v: np.ndarray) -> int:
    """Deterministic choice (``T -> 0``): the first minimiser in candidate order."""
    return int(np.argmin(e_v))


def boltzmann_weights(e_v: np.ndarray, temperature: float) -> np.ndarray:
    """Unnormalised ``exp(-(E_v - min E_v)/T)``, each in ``[0, 1]``, the best exactly 1."""
    return np.exp(-(e_v - e_v.min()) / temperature)


def boltzmann(e_v: np.ndarray, temperature: float) -> np.ndarray:
    """Eq. (7): the probabilities ``pi(v)`` of all K candidates (they sum to 1)."""
    w = boltzmann_weights(e_v, temperature)
    return w / w.sum()


def sample(weights: np.ndarray, u: float) -> int:
    """Inverse-CDF draw from unnormalised ``weights`` with one uniform ``u`` in [0, 1):
    the first index whose cumulative weight exceeds ``u * total``."""
    c = np.cumsum(weights)
    return int(min(np.searchsorted(c, u * c[-1], side="right"), len(c) - 1))


def eligibility(E: np.ndarray, probs: np.ndarray, chosen: int, temperature: float) -> np.ndarray:
    """Eq. (14)-(15): ``e_k = d ln pi(v_t) / d b_k = -(E_k(v_t) - <E_k>) / T``, shape (n_terms,)."""
    return -(E[chosen] - probs @ E) / temperature
