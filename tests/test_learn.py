"""The REINFORCE rule (Eq. 16) against a hand computation, and its reproducibility."""

import json
import math

import numpy as np
import pytest

from pathplan_cli.config import Experiment, World, parse
from pathplan_cli.core.objective import Scene
from pathplan_cli.learn.reinforce import LearnerState, reference_chunk, run

TINY = {
    "arena": {"width": 10, "height": 10},
    "start": [5, 5],
    "goal": [6, 5],
    "goal_radius": 0.5,
    "candidates": {"v_max": 1, "step": 1},
    "max_steps": 1,
}


def tiny(eps=0.01, **learning):
    w = parse(World, TINY, "tiny")
    e = parse(Experiment, {"learning": {"epsilon": eps, **learning}}, "exp")
    return Scene.build(w, e), e


def test_one_learning_step_equals_hand_computation():
    scene, exp = tiny()
    # Candidates in order (-1,0), (0,-1), (0,0), (0,1), (1,0); r = (5,5), goal (6,5), v_prev = 0.
    # Hand: G = |g - r'| - 1; E_goal = sgn(G) G^2; E_smth = |v|^2; E_clsn = -Dist(r')^2 (walls only, < L).
    s = math.sqrt(2) - 1
    E = np.array(
        [
            [1.0, 1.0, -16.0],  # r' = (4,5): G = 1, Dist 4
            [s * s, 1.0, -16.0],  # r' = (5,4): G = sqrt2 - 1, Dist 4
            [0.0, 0.0, -25.0],  # stay: Dist 5
            [s * s, 1.0, -16.0],  # r' = (5,6)
            [-1.0, 1.0, -16.0],  # r' = (6,5): G = -1, Dist 4 -> arrives
        ]
    )
    ev = E.sum(axis=1)  # b = (1,1,1)
    w = np.exp(-(ev - ev.min()) / 5.0)
    p = w / w.sum()
    u = 0.999  # beyond the cumulative mass of the first four: picks (1, 0)
    assert np.cumsum(p)[3] < u
    elig = -(E[4] - p @ E) / 5.0
    R = 0.5 * 10.0 + 0.5 * 10.0 * 4.0 / 15.0  # arrives at N = 1; d_min = 4 (wall at x = 10)
    expected_b = np.ones(3) + 0.01 * R * elig

    state = LearnerState.start(exp)
    from pathplan_cli.core.records import EpisodeBatch

    out = EpisodeBatch.empty(1, scene.max_steps)
    reference_chunk(scene, exp, state, np.array([[u]]), out)
    assert out.arrived[0] and out.steps[0] == 1
    assert out.R[0] == pytest.approx(R, rel=1e-12)
    np.testing.assert_allclose(out.eligibility[0], elig, rtol=1e-12)
    np.testing.assert_allclose(state.b, expected_b, rtol=1e-12)
    np.testing.assert_allclose(out.b_before[0], np.ones(3))
    np.testing.assert_allclose(out.b_after[0], expected_b, rtol=1e-12)


def test_batch_variant_sums_updates_at_frozen_weights():
    scene, exp = tiny(batch=2)
    state = LearnerState.start(exp)
    from pathplan_cli.core.records import EpisodeBatch

    out = EpisodeBatch.empty(2, 1)
    reference_chunk(scene, exp, state, np.array([[0.999], [0.1]]), out)
    np.testing.assert_array_equal(out.b_before[1], out.b_before[0])  # frozen inside the batch
    np.testing.assert_array_equal(out.b_after[0], out.b_before[0])  # no update after the first
    step = 0.01 * (out.R[0] * out.eligibility[0] + out.R[1] * out.eligibility[1])
    np.testing.assert_allclose(state.b, 1 + step, rtol=1e-12)


def test_clip_keeps_weights_non_negative():
    scene, exp = tiny(eps=10.0, clip_weights=True)
    state = LearnerState.start(exp)
    run(scene, exp, state, 20, chunk=5)
    assert (state.b >= 0).all()


def test_baseline_is_running_mean_and_changes_the_step():
    scene, exp = tiny(baseline=3)
    state = LearnerState.start(exp)
    seen = []
    run(scene, exp, state, 6, chunk=6, on_chunk=lambda b, s: seen.extend(b.R[: b.n].tolist()))
    # exact mean for the first 3 episodes, then exponential with rate 1/3
    m = 0.0
    for k, r in enumerate(seen):
        m += max(1 / (k + 1), 1 / 3) * (r - m)
    assert state.baseline == pytest.approx(m, rel=1e-12)


def _run_to(scene, exp, n, chunk):
    state = LearnerState.start(exp)
    return run(scene, exp, state, n, chunk=chunk)


def test_same_seed_same_weights_and_chunking_does_not_matter():
    w = parse(World, {**TINY, "max_steps": 6, "goal": [8, 5], "candidates": {"v_max": 2}}, "t")
    e = parse(Experiment, {"learning": {"epsilon": 0.01, "seed": 3}}, "e")
    scene = Scene.build(w, e)
    a = _run_to(scene, e, 30, 30)
    b = _run_to(scene, e, 30, 7)
    np.testing.assert_array_equal(a.b, b.b)
    other = parse(Experiment, {"learning": {"epsilon": 0.01, "seed": 4}}, "e")
    c = _run_to(scene, other, 30, 30)
    assert not np.array_equal(a.b, c.b)


def test_resume_from_a_json_checkpoint_is_bit_for_bit():
    w = parse(World, {**TINY, "max_steps": 6, "goal": [8, 5], "candidates": {"v_max": 2}}, "t")
    e = parse(Experiment, {"learning": {"epsilon": 0.01, "seed": 5, "baseline": 4}}, "e")
    scene = Scene.build(w, e)
    whole = _run_to(scene, e, 40, 10)
    half = _run_to(scene, e, 20, 10)
    resumed = LearnerState.from_dict(json.loads(json.dumps(half.to_dict())))
    run(scene, e, resumed, 40, chunk=10)
    np.testing.assert_array_equal(whole.b, resumed.b)
    assert whole.baseline == resumed.baseline
    assert whole.rng.bit_generator.state == resumed.rng.bit_generator.state


def test_long_episodes_get_small_chunks_with_the_same_result():
    """A chunk is capped at CHUNK_STEPS steps; chunk boundaries change no result (randomness contract)."""
    import numpy as np

    from pathplan_cli.config import Experiment, World, parse
    from pathplan_cli.core.objective import Scene
    from pathplan_cli.learn.reinforce import CHUNK_STEPS, LearnerState, run

    world = parse(World, {"arena": {"width": 60, "height": 60}, "start": [10, 10], "goal": [50, 50],
                          "candidates": {"v_max": 3, "step": 1}, "max_steps": 200}, "w")  # fmt: skip
    exp = Experiment()
    scene = Scene.build(world, exp)
    sizes = []
    a = run(scene, exp, LearnerState.start(exp), 24, chunk=1000, on_chunk=lambda b, s: sizes.append(b.capacity))
    b = run(scene, exp, LearnerState.start(exp), 24, chunk=7)
    assert sizes[0] == 1000  # 1000 x 200 steps fits under the cap
    np.testing.assert_array_equal(a.b, b.b)
    import pathplan_cli.learn.reinforce as rf

    old = rf.CHUNK_STEPS
    try:
        rf.CHUNK_STEPS = 2000
        sizes.clear()
        c = run(scene, exp, LearnerState.start(exp), 24, chunk=1000, on_chunk=lambda b, s: sizes.append(b.capacity))
    finally:
        rf.CHUNK_STEPS = old
    assert sizes[0] == 10 and CHUNK_STEPS == old
    np.testing.assert_array_equal(a.b, c.b)
