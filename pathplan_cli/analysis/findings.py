"""The paper's four findings (Sect. 4) as checks on a run's numbers. No I/O.

The paper reports, for its world under its constants (``docs/model.md``):

1. the deterministic path at ``b = (1, 1, 1)`` ran into an obstacle at time 15 (Fig. 5);
2. the mean reward before learning was 4.35 ...
3. ... and rose to 8.17 over 10^6 episodes, mostly from ``R_dist``, while
   ``b3`` grew gradually (Figs. 3-4);
4. the deterministic path at the learned weights does not collide and arrives
   no later (Fig. 6).

Fig. 3's shape - R averaged over windows of 10,000 episodes "increased from 4.35
to 8.17 at the end of learning", ``b3`` growing "gradually" (Fig. 4) - is judged
by five more checks on the learning curve (:func:`curve`, :func:`curve_verdicts`):
(a) the first window's mean R is 4.35 +- 0.5; (b) the last window's is
8.17 +- 0.5; (c) the curve rises over the run: the window at 10 % of the run is
less than halfway from the first window to the last, and the window at 50 % is
below the last by at least a quarter of the gain; (d) ``b3`` at the end > at
mid-run > at 10 % > at the start; (e) more of the gain (first -> last window)
from ``R_dist`` than from ``R_time``.

:func:`windows` and :func:`b3_course` turn a run's per-episode arrays into the
numbers the criteria read; :func:`crit1` .. :func:`crit4` return a verdict dict
with ``ok``, ``why`` (the reason it passed, or the first check that failed) and
the numbers it judged. Both ``make reproduce`` (``pathplan_cli.runs.reproduce``) and
``scripts/search_world.py`` judge with these; where the two used to differ, the
reading behind the README's table is kept:

* the windows are the first and the last ``window`` episodes of the run
  (halved for a run shorter than two windows), not aligned blocks;
* the gains of criterion 3 are measured from the stochastic policy at the
  initial weights ("before learning", criterion 2's episodes), never from the
  first window of learning;
* criterion 4 fails when the initial path never arrives (nothing to be "no
  later" than).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

PAPER = {
    "R_before": 4.35,
    "R_after": 8.17,
    "collision_time": 15,
    "wall_time": "17 h (SUN Ultra 30, 248 MHz UltraSPARC-II)",
}
"""What the paper reports (Sect. 4, Figs. 3-6)."""

LABELS = {
    1: "1 collides at t=13-17, arrives <= ~20",
    2: "2 R at b0 = 4.35 ± 0.6",
    3: "3 last-window R >= 8, gain mostly R_dist, b3 grows",
    4: "4 learned path: no collision, no later",
}
"""The criteria in one line each (the verdict table's header)."""

CURVE_LABELS = {
    "a": "a first window 4.35 ± 0.5",
    "b": "b last window 8.17 ± 0.5",
    "c": "c rises over the run",
    "d": "d b3: 10 % < mid < end",
    "e": "e gain mostly R_dist",
}
"""Fig. 3's shape (:func:`curve_verdicts`), one line each."""


@dataclass(frozen=True)
class Targets:
    """How closely a run must match the paper."""

    collision_time: tuple[int, int] = (13, 17)
    """Criterion 1: first collision of the deterministic path at b0, inclusive window (paper: 15, Fig. 5)."""
    arrival_max: int = 22
    """Criterion 1: "arrives within about 20 steps" (read as at most 22)."""
    R_before: float = PAPER["R_before"]
    R_before_tol: float = 0.6
    """Criterion 2: mean R under the stochastic policy at b0 within ``R_before +- R_before_tol``."""
    R_after_min: float = 8.0
    """Criterion 3: mean R of the last window at least this (paper: 8.17)."""
    window: int = 10_000
    """Episodes per window (the paper's Fig. 3 averages over 10,000)."""
    first_tol: float = 0.5
    """Curve (a): the first window's mean R within ``R_before +- first_tol``."""
    R_after: float = PAPER["R_after"]
    last_tol: float = 0.5
    """Curve (b): the last window's mean R within ``R_after +- last_tol``."""
    early: float = 0.1
    """Curve (c), (d): the early point, as a fraction of the run."""
    early_share_max: float = 0.5
    """Curve (c): the early window has risen less than this share of the gain (first -> last)."""
    late_share_min: float = 0.25
    """Curve (c): the mid-run window is below the last by at least this share of the gain."""


TARGETS = Targets()


# ----------------------------------------------------------------- arrays -> numbers
def windows(R: np.ndarray, R_time: np.ndarray, R_dist: np.ndarray, window: int = TARGETS.window) -> dict:
    """Mean ``R``, ``R_time``, ``R_dist`` (Sect. 4.1) over the first and the last ``window``
    episodes of a learning run -> ``{"window": w, "first": {...}, "last": {...}}``.

    ``w = window``, or half the run (at least 1) if that is shorter."""
    cols = {"R": np.asarray(R, float), "R_time": np.asarray(R_time, float), "R_dist": np.asarray(R_dist, float)}
    w = min(int(window), max(1, len(cols["R"]) // 2))
    return {
        "window": w,
        "first": {k: float(v[:w].mean()) for k, v in cols.items()},
        "last": {k: float(v[-w:].mean()) for k, v in cols.items()},
    }


def b3_course(b_start: float, b_after: np.ndarray) -> tuple[float, float, float]:
    """``b3`` at the start, after the episode at the run's midpoint and at the end.

    ``b_after``: the weights after each episode, shape (n, 3) (Eq. 13-16)."""
    b = np.asarray(b_after, float)
    return float(b_start), float(b[len(b) // 2, 2]), float(b[-1, 2])


def _window_ending(x: np.ndarray, end: int, w: int) -> float:
    e = min(max(int(end), w), len(x))
    return float(x[e - w : e].mean())


def curve(
    R: np.ndarray,
    R_time: np.ndarray,
    R_dist: np.ndarray,
    b_after: np.ndarray,
    b_start: float,
    window: int = TARGETS.window,
    early: float = TARGETS.early,
) -> dict:
    """The points of a learning curve (Fig. 3) and of ``b3`` (Fig. 4) that :func:`curve_verdicts` judges.

    Mean R, R_time, R_dist over the first ``w`` episodes (``first``), the ``w``
    episodes ending at ``early`` and at half of the run (``early``, ``mid``), and the
    last ``w`` (``last``); ``w`` as in :func:`windows`. For 10^6 episodes in windows of
    10^4 these are the blocks 1, 10, 50 and 100 of Fig. 3. ``b3``: at the start,
    after episode ``int(f * n)`` for ``f`` = early and 0.5 (as :func:`b3_course`),
    and at the end. ``b_after`` (n, 3): the weights after each episode."""
    cols = {"R": np.asarray(R, float), "R_time": np.asarray(R_time, float), "R_dist": np.asarray(R_dist, float)}
    n = len(cols["R"])
    w = min(int(window), max(1, n // 2))
    ends = {"first": w, "early": round(early * n), "mid": round(0.5 * n), "last": n}
    out: dict = {"window": w, "episodes": n}
    for name, e in ends.items():
        out[name] = {k: _window_ending(v, e, w) for k, v in cols.items()}
    b = np.asarray(b_after, float)
    out["b3"] = [float(b_start), float(b[min(n - 1, int(early * n)), 2]), float(b[n // 2, 2]), float(b[-1, 2])]
    return out


# ------------------------------------------------------------------------ verdicts
def _verdict(checks: Sequence[tuple[bool, str]], passed: str, **numbers) -> dict:
    failed = [why for ok, why in checks if not ok]
    return {"ok": not failed, "why": failed[0] if failed else passed, **numbers}


def crit1(arrival: int | None, collisions: Sequence[int], t: Targets = TARGETS) -> dict:
    """Fig. 5: the deterministic path at b0 first collides at ``t.collision_time`` and arrives
    by ``t.arrival_max``. ``arrival``: arrival time or None (timeout); ``collisions``: the
    collision times in order."""
    cs = [int(c) for c in collisions]
    fc = cs[0] if cs else None
    lo, hi = t.collision_time
    return _verdict(
        [
            (fc is not None, "no collision"),
            (fc is not None and lo <= fc <= hi, f"first collision at t={fc}, not in {lo}-{hi}"),
            (arrival is not None, "never arrives"),
            (arrival is not None and arrival <= t.arrival_max, f"arrives at t={arrival} > {t.arrival_max}"),
        ],
        f"collides at t={fc}, arrives at t={arrival}",
        first_collision=fc,
        collisions=cs,
        arrival=arrival,
    )


def crit2(mean_R: float, t: Targets = TARGETS) -> dict:
    """Sect. 4: mean R of the stochastic policy (Eq. 7) at b0, before any learning, close to 4.35."""
    m = float(mean_R)
    d = m - t.R_before
    return _verdict(
        [(abs(d) <= t.R_before_tol, f"mean R {m:.3f} is {d:+.3f} from {t.R_before}")],
        f"mean R {m:.3f} within {t.R_before} ± {t.R_before_tol}",
        mean_R=m,
    )


def crit3(
    last: dict[str, float],
    before: dict[str, float],
    b3: tuple[float, float, float],
    t: Targets = TARGETS,
) -> dict:
    """Figs. 3-4: learning raised mean R to >= ``t.R_after_min`` (paper: 4.35 -> 8.17), more of
    the gain from ``R_dist`` than from ``R_time`` (with c1 = c2 the shares compare directly),
    and ``b3`` grew: start < midpoint < end.

    ``last``: mean R, R_time, R_dist of the last window (:func:`windows`); ``before``: mean
    R_time, R_dist of the stochastic policy at b0; ``b3``: :func:`b3_course`."""
    gain_time = float(last["R_time"] - before["R_time"])
    gain_dist = float(last["R_dist"] - before["R_dist"])
    s, m, e = b3
    return _verdict(
        [
            (last["R"] >= t.R_after_min, f"last-window R {last['R']:.3f} < {t.R_after_min}"),
            (gain_dist > gain_time, f"gain in R_dist {gain_dist:+.3f} <= gain in R_time {gain_time:+.3f}"),
            (s < m < e, f"b3 did not grow: {s:.3f} -> {m:.3f} -> {e:.3f}"),
        ],
        f"R {last['R']:.3f}, gains R_time {gain_time:+.3f} R_dist {gain_dist:+.3f}, b3 {s:.3f} -> {m:.3f} -> {e:.3f}",
        R_last=float(last["R"]),
        gain_time=gain_time,
        gain_dist=gain_dist,
        b3=[float(s), float(m), float(e)],
    )


def crit4(arrival_before: int | None, arrival_after: int | None, collisions_after: Sequence[int]) -> dict:
    """Fig. 6: the deterministic path at the learned weights has no collision and arrives no
    later than the one at b0 (both must arrive)."""
    cs = [int(c) for c in collisions_after]
    a0, a1 = arrival_before, arrival_after
    return _verdict(
        [
            (not cs, f"collides at t={', '.join(map(str, cs))}"),
            (a1 is not None, "the learned path never arrives"),
            (a0 is not None, "the initial path never arrives"),
            (a0 is None or a1 is None or a1 <= a0, f"arrives at t={a1}, later than t={a0}"),
        ],
        f"no collision, arrives at t={a1} (b0: t={a0})",
        collisions=cs,
        arrival=a1,
        arrival_before=a0,
    )


# ------------------------------------------------------------------- Fig. 3's shape
def _window_near(c: dict, window: str, target: float, tol: float, numbers: str) -> dict:
    """``c[window]``'s mean R within ``target`` ± ``tol``; the number reported as ``numbers``."""
    m = c[window]["R"]
    d = m - target
    return _verdict(
        [(abs(d) <= tol, f"{window}-window R {m:.3f} is {d:+.3f} from {target}")],
        f"{window}-window R {m:.3f} within {target} ± {tol}",
        **{numbers: m},
    )


def crit_first(c: dict, t: Targets = TARGETS) -> dict:
    """Curve (a): the first window of learning averages 4.35 (Fig. 3's start), within ``t.first_tol``."""
    return _window_near(c, "first", t.R_before, t.first_tol, "R_first")


def crit_last(c: dict, t: Targets = TARGETS) -> dict:
    """Curve (b): the last window averages 8.17 (Fig. 3's end), within ``t.last_tol``."""
    return _window_near(c, "last", t.R_after, t.last_tol, "R_last")


def crit_rise(c: dict, t: Targets = TARGETS) -> dict:
    """Curve (c): R rises over the whole run, not in a step at its start. With ``gain`` = last -
    first window: early - first < ``t.early_share_max`` * gain, last - mid >= ``t.late_share_min`` * gain."""
    r0, r1, r5, rl = (c[k]["R"] for k in ("first", "early", "mid", "last"))
    gain = rl - r0
    s1 = (r1 - r0) / gain if gain > 0 else float("nan")
    s5 = (rl - r5) / gain if gain > 0 else float("nan")
    return _verdict(
        [
            (gain > 0, f"no gain: last window {rl:.3f} <= first {r0:.3f}"),
            (
                gain > 0 and r1 - r0 < t.early_share_max * gain,
                f"the window at {t.early:.0%} has {s1:.0%} of the gain (>= {t.early_share_max:.0%})",
            ),
            (
                gain > 0 and rl - r5 >= t.late_share_min * gain,
                f"the mid-run window is {s5:.0%} of the gain below the last (< {t.late_share_min:.0%})",
            ),
        ],
        f"R {r0:.3f} -> {r1:.3f} ({t.early:.0%}) -> {r5:.3f} (50 %) -> {rl:.3f}: "
        f"{s1:.0%} of the gain by {t.early:.0%}, {s5:.0%} after mid-run",
        R=[r0, r1, r5, rl],
        gain=gain,
        share_early=s1,
        share_late=s5,
    )


def crit_b3(c: dict, t: Targets = TARGETS) -> dict:
    """Curve (d): ``b3`` grew gradually (Fig. 4): at the end > at mid-run > at ``t.early`` > at the start."""
    s, e1, m, e = c["b3"]
    return _verdict(
        [(s < e1 < m < e, f"b3 did not grow gradually: {s:.3f} -> {e1:.3f} -> {m:.3f} -> {e:.3f}")],
        f"b3 {s:.3f} -> {e1:.3f} ({t.early:.0%}) -> {m:.3f} (50 %) -> {e:.3f}",
        b3=[float(s), float(e1), float(m), float(e)],
    )


def crit_gain(c: dict) -> dict:
    """Curve (e): the gain from the first to the last window is mostly ``R_dist`` (with c1 = c2,
    ``R_dist`` gained more than ``R_time``)."""
    gt = c["last"]["R_time"] - c["first"]["R_time"]
    gd = c["last"]["R_dist"] - c["first"]["R_dist"]
    return _verdict(
        [(gd > gt, f"gain in R_dist {gd:+.3f} <= gain in R_time {gt:+.3f} (first -> last window)")],
        f"gains first -> last window: R_dist {gd:+.3f}, R_time {gt:+.3f}",
        gain_time=float(gt),
        gain_dist=float(gd),
    )


def curve_verdicts(c: dict, t: Targets = TARGETS) -> dict[str, dict]:
    """Fig. 3's shape, (a)-(e) of :data:`CURVE_LABELS`, for one seed's :func:`curve`."""
    return {"a": crit_first(c, t), "b": crit_last(c, t), "c": crit_rise(c, t), "d": crit_b3(c, t), "e": crit_gain(c)}
