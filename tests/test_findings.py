"""The paper's four findings (analysis.findings) on hand-built numbers whose verdicts are known."""

import numpy as np
import pytest

from pathplan_cli.analysis import findings as f
from pathplan_cli.analysis.report import SeedResult

BEFORE = {"R": 4.4, "R_time": 6.7, "R_dist": 2.3}
LAST = {"R": 9.1, "R_time": 9.0, "R_dist": 9.2}


# ---------------------------------------------------------------- criterion 1 (Fig. 5)
@pytest.mark.parametrize("first", [13, 15, 17])
def test_crit1_passes_for_a_first_collision_in_the_window(first):
    v = f.crit1(21, [first, first + 1])
    assert v["ok"] and v["first_collision"] == first and v["collisions"] == [first, first + 1]


@pytest.mark.parametrize(
    ("arrival", "collisions", "why"),
    [
        (21, [], "no collision"),
        (21, [12, 15], "first collision at t=12"),  # the first one counts, not any one
        (21, [18], "first collision at t=18"),
        (None, [15], "never arrives"),
        (23, [15], "arrives at t=23 > 22"),
    ],
)
def test_crit1_fails_for_its_reason(arrival, collisions, why):
    v = f.crit1(arrival, collisions)
    assert not v["ok"] and v["why"].startswith(why)


def test_crit1_arrival_boundary_is_inclusive():
    assert f.crit1(22, [15])["ok"]


# ---------------------------------------------------------------- criterion 2
@pytest.mark.parametrize(("mean", "ok"), [(4.35, True), (3.76, True), (4.94, True), (3.74, False), (4.96, False)])
def test_crit2_is_the_paper_value_within_the_tolerance(mean, ok):
    v = f.crit2(mean)
    assert v["ok"] is ok and v["mean_R"] == mean
    if not ok:
        assert "from 4.35" in v["why"]


# ---------------------------------------------------------------- criterion 3 (Figs. 3-4)
def test_crit3_passes_when_R_is_high_the_gain_from_R_dist_and_b3_grows():
    v = f.crit3(LAST, BEFORE, (1.0, 1.3, 1.4))
    assert v["ok"], v["why"]
    assert v["gain_time"] == pytest.approx(2.3) and v["gain_dist"] == pytest.approx(6.9)


@pytest.mark.parametrize(
    ("last", "b3", "why"),
    [
        ({**LAST, "R": 7.99}, (1.0, 1.3, 1.4), "last-window R 7.990 < 8.0"),
        ({**LAST, "R_dist": 4.0}, (1.0, 1.3, 1.4), "gain in R_dist +1.700 <= gain in R_time +2.300"),
        (LAST, (1.0, 1.3, 1.3), "b3 did not grow"),  # flat second half
        (LAST, (1.0, 0.9, 1.4), "b3 did not grow"),  # dipped below the start
    ],
)
def test_crit3_fails_for_its_reason(last, b3, why):
    v = f.crit3(last, BEFORE, b3)
    assert not v["ok"] and v["why"].startswith(why)


def test_crit3_equal_gains_fail():
    v = f.crit3({"R": 9.0, "R_time": 9.0, "R_dist": 5.0}, {"R_time": 6.5, "R_dist": 2.5}, (1.0, 1.3, 1.4))
    assert v["gain_time"] == v["gain_dist"] == 2.5 and not v["ok"]


def test_crit3_R_boundary_is_inclusive():
    assert f.crit3({**LAST, "R": 8.0}, BEFORE, (1.0, 1.3, 1.4))["ok"]


def test_crit3_gains_are_from_before_learning_not_from_the_first_window():
    # learning R_dist fast and R_time slowly from 'before': gain_dist > gain_time even if the
    # first window already holds most of the R_dist gain
    R_time = np.r_[np.full(50, 6.8), np.full(50, 9.0)]
    R_dist = np.r_[np.full(50, 9.0), np.full(50, 9.2)]
    win = f.windows(R_time + R_dist, R_time, R_dist, window=50)
    assert win["first"]["R_dist"] == 9.0
    assert f.crit3({**win["last"], "R": 9.1}, BEFORE, (1, 2, 3))["ok"]


# ---------------------------------------------------------------- criterion 4 (Fig. 6)
@pytest.mark.parametrize("after", [19, 21])
def test_crit4_passes_for_a_safe_path_no_later(after):
    v = f.crit4(21, after, [])
    assert v["ok"] and v["arrival"] == after and v["arrival_before"] == 21


@pytest.mark.parametrize(
    ("before", "after", "collisions", "why"),
    [
        (21, 21, [14], "collides at t=14"),
        (21, 24, [], "arrives at t=24, later than t=21"),
        (21, None, [], "the learned path never arrives"),
        (None, 21, [], "the initial path never arrives"),
    ],
)
def test_crit4_fails_for_its_reason(before, after, collisions, why):
    v = f.crit4(before, after, collisions)
    assert not v["ok"] and v["why"] == why


# ---------------------------------------------------------------- arrays -> numbers
def test_windows_are_the_first_and_last_episodes_halved_for_a_short_run():
    R = np.arange(10.0)
    w = f.windows(R, 2 * R, 3 * R, window=4)
    assert w["window"] == 4 and w["first"]["R"] == 1.5 and w["last"]["R"] == 7.5 and w["last"]["R_dist"] == 22.5
    w = f.windows(R, R, R, window=100)  # shorter than two windows: half the run each
    assert w["window"] == 5 and w["first"]["R"] == 2.0 and w["last"]["R"] == 7.0
    assert f.windows(np.ones(1), np.ones(1), np.ones(1))["window"] == 1


def test_b3_course_reads_the_midpoint_and_the_end():
    b = np.zeros((5, 3))
    b[:, 2] = [1.1, 1.2, 1.3, 1.4, 1.5]
    assert f.b3_course(1.0, b) == (1.0, 1.3, 1.5)


def test_seed_result_verdicts_use_the_findings():
    r = SeedResult(
        seed=1,
        run_dir=None,
        episodes=100,
        window=10,
        wall_seconds=None,
        initial=[1.0, 1.0, 1.0],
        final=[1.1, 0.6, 1.4],
        before=BEFORE,
        first=BEFORE,
        last=LAST,
        b3=(1.0, 1.3, 1.4),
        det_before={"arrival_time": 21, "collision_steps": [15]},
        det_after={"arrival_time": 24, "collision_steps": []},
    )
    v = r.verdicts()
    assert [v[k]["ok"] for k in (1, 2, 3, 4)] == [True, True, True, False]
    assert list(r.criteria()) == list(f.LABELS.values())


# ------------------------------------------------------- Fig. 3's shape, curve (a)-(e)
N, W = 1000, 10  # 100 windows, as 10^6 episodes in windows of 10^4


def _blocks(first, early, mid, last, fill=None):
    """Per-episode values, constant per window of W, with the windows that curve() reads set."""
    fill = (first + last) / 2 if fill is None else fill
    v = np.full(N // W, float(fill))
    v[0], v[9], v[49], v[99] = first, early, mid, last
    return np.repeat(v, W)


def _curve(R=(4.35, 5.0, 6.5, 8.17), R_time=None, R_dist=None, b3=(1.1, 1.5, 2.0)):
    R = _blocks(*R)
    if R_time is None:  # R = (R_time + R_dist) / 2: R_time flat at its first value, the gain in R_dist
        R_time = np.full(N, 8.0)
    else:
        R_time = _blocks(*R_time)
    R_dist = 2 * R - R_time if R_dist is None else _blocks(*R_dist)
    b = np.ones((N, 3))
    b[:, 2] = np.interp(np.arange(N), [0, 100, 500, N - 1], [1.0, *b3])
    return f.curve(R, R_time, R_dist, b, 1.0, window=W)


def test_curve_reads_the_first_10pc_mid_and_last_windows():
    R = np.repeat(np.arange(100.0), W)  # window i holds i
    b = np.zeros((N, 3))
    b[:, 2] = np.arange(N)
    c = f.curve(R, R, 2 * R, b, 1.0, window=W)
    assert c["window"] == W and c["episodes"] == N
    assert [c[k]["R"] for k in ("first", "early", "mid", "last")] == [0, 9, 49, 99]
    assert c["mid"]["R_dist"] == 98
    assert c["b3"] == [1.0, 100, 500, 999]  # after episodes int(0.1 n), n // 2 (as b3_course), the last


def test_a_paper_like_curve_passes_every_check():
    v = f.curve_verdicts(_curve())
    assert all(x["ok"] for x in v.values()), {k: x["why"] for k, x in v.items()}
    assert list(v) == list(f.CURVE_LABELS)
    assert v["c"]["gain"] == pytest.approx(8.17 - 4.35)


def test_the_old_fig1_step_fails_a_and_c():
    # measured shape of the old world: 8.44 in the first window, 9.07 at 10 %, 9.32 at the end
    v = f.curve_verdicts(_curve(R=(8.44, 9.07, 9.24, 9.32)))
    assert not v["a"]["ok"] and not v["b"]["ok"]
    assert not v["c"]["ok"] and v["c"]["why"].startswith("the window at 10% has 72% of the gain")


@pytest.mark.parametrize(("first", "ok"), [(4.849, True), (4.851, False), (3.851, True), (3.849, False)])
def test_a_first_window_boundary(first, ok):
    v = f.crit_first(_curve(R=(first, 5.0, 6.5, 8.17)))
    assert v["ok"] is ok and v["R_first"] == pytest.approx(first)
    if not ok:
        assert v["why"].startswith(f"first-window R {first:.3f} is")


@pytest.mark.parametrize(("last", "ok"), [(8.669, True), (8.671, False), (7.671, True), (7.669, False)])
def test_b_last_window_boundary(last, ok):
    v = f.crit_last(_curve(R=(4.35, 5.0, 6.5, last)))
    assert v["ok"] is ok and v["R_last"] == pytest.approx(last)


@pytest.mark.parametrize(
    ("R", "ok", "why"),
    [
        ((4.0, 5.99, 6.5, 8.0), True, ""),
        ((4.0, 6.0, 6.5, 8.0), False, "the window at 10% has 50% of the gain"),  # exactly halfway fails
        ((4.0, 5.0, 7.0, 8.0), True, ""),  # exactly a quarter below the last passes
        ((4.0, 5.0, 7.01, 8.0), False, "the mid-run window is 25% of the gain below the last"),
        ((4.0, 4.0, 4.0, 4.0), False, "no gain"),
        ((4.0, 3.0, 3.0, 3.5), False, "no gain"),
    ],
)
def test_c_rise_boundaries(R, ok, why):
    v = f.crit_rise(_curve(R=R))
    assert v["ok"] is ok, v["why"]
    assert v["why"].startswith(why)


@pytest.mark.parametrize(
    ("b3", "ok"),
    [((1.1, 1.5, 2.0), True), ((1.0, 1.5, 2.0), False), ((1.5, 1.5, 2.0), False), ((1.1, 2.0, 2.0), False)],
)
def test_d_b3_grows_strictly_from_start_to_10pc_to_mid_to_end(b3, ok):
    v = f.crit_b3(_curve(b3=b3))
    assert v["ok"] is ok and v["b3"][1:] == pytest.approx(list(b3))


def test_e_gain_mostly_R_dist():
    # R_time 6 -> 8 (+2), R_dist 2 -> 8.34 (+6.34): passes
    assert f.crit_gain(_curve(R_time=(6, 6, 7, 8)))["ok"]
    # R_time and R_dist both gain 3.5: equal gains fail
    v = f.crit_gain(_curve(R_time=(6.0, 6.5, 8.0, 9.5), R_dist=(2.5, 3.5, 5.0, 6.0)))
    assert not v["ok"] and v["gain_time"] == pytest.approx(v["gain_dist"])


def test_seed_result_with_a_curve_judges_fig3s_shape_too():
    r = SeedResult(
        seed=0,
        run_dir=None,
        episodes=N,
        window=W,
        wall_seconds=None,
        initial=[1.0, 1.0, 1.0],
        final=[1.1, 0.6, 2.0],
        before=BEFORE,
        first=BEFORE,
        last=LAST,
        b3=(1.0, 1.5, 2.0),
        det_before={"arrival_time": 21, "collision_steps": [15]},
        det_after={"arrival_time": 21, "collision_steps": []},
        curve=_curve(R=(8.44, 9.07, 9.24, 9.32)),  # the old fig1's step
    )
    v = r.verdicts()
    assert list(v) == [1, 2, 3, 4, "a", "b", "c", "d", "e"]
    assert [v[k]["ok"] for k in "abcde"] == [False, False, False, True, True]
    assert list(r.criteria()) == [*f.LABELS.values(), *f.CURVE_LABELS.values()]
