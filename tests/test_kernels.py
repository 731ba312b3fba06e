"""The compiled learning loop (fast.make_runner) against the readable reference_chunk.

Trajectories, steps, collisions and arrivals must agree exactly; rewards and
clearances to rounding; eligibilities and weights to 1e-9 relative (the
kernel's exp and its sums over candidates round differently, see fast/step.py).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pathplan_cli import config
from pathplan_cli.config import Experiment, World
from pathplan_cli.core.objective import Scene
from pathplan_cli.core.records import EpisodeBatch
from pathplan_cli.errors import PathplanError
from pathplan_cli.fast import FastPathRefused, Reason, Refusal, make_runner, step
from pathplan_cli.fast.geometry import segment_clearance
from pathplan_cli.fast.loop import episodes
from pathplan_cli.learn.reinforce import LearnerState, reference_chunk
from pathplan_cli.learn.runner import why_slow

REPO = Path(__file__).resolve().parent.parent

SMALL = {  # every obstacle type, a sliver triangle for corner cuts, a moving start
    "name": "small",
    "arena": {"width": 60, "height": 50},
    "start": [6, 6],
    "goal": [52, 42],
    "initial_velocity": [2, 1],
    "goal_radius": 3,
    "candidates": {"v_max": 6, "step": 1},
    "max_steps": 40,
    "obstacles": [
        {"type": "rectangle", "min": [18, 10], "max": [26, 22]},
        {"type": "circle", "center": [38, 30], "radius": 5},
        {"type": "polygon", "vertices": [[20, 26], [34, 21], [22, 28]]},
    ],
}
HALF = {  # s = 0.5, a robot radius, a non-integer start: still an exact lattice
    "name": "half",
    "arena": {"width": 30, "height": 24},
    "start": [3.5, 4.0],
    "goal": [26, 20],
    "goal_radius": 1.5,
    "robot_radius": 0.75,
    "candidates": {"v_max": 3, "step": 0.5},
    "max_steps": 40,
    "obstacles": [
        {"type": "polygon", "vertices": [[10, 6], [16, 8], [12, 14]]},
        {"type": "circle", "center": [20, 15], "radius": 2.5},
    ],
}

THIN = {  # obstacles of width 0.5 strictly between lattice points: only the segment check sees them
    "name": "thin",
    "arena": {"width": 60, "height": 50},
    "start": [6, 25],
    "goal": [54, 25],
    "goal_radius": 3,
    "candidates": {"v_max": 6, "step": 1},
    "max_steps": 40,
    "obstacles": [
        {"type": "rectangle", "min": [15.25, 12], "max": [15.75, 38]},
        {"type": "polygon", "vertices": [[27.25, 8], [27.75, 8], [27.5, 42]]},  # needle
        {"type": "polygon", "vertices": [[36, 30.25], [48, 30.75], [36, 30.75]]},  # sliver
        {"type": "rectangle", "min": [40.25, 14], "max": [40.75, 30]},
    ],
}


def small(**changes) -> World:
    return config.parse(World, {**SMALL, **changes}, "test")


def experiment(**learning) -> Experiment:
    weights = learning.pop("weights", (1.0, 1.0, 1.0))
    temperature = learning.pop("temperature", 5.0)
    return config.parse(
        Experiment,
        {"objective": {"weights": list(weights)}, "policy": {"temperature": temperature}, "learning": learning},
        "test",
    )


def both(world: World, exp: Experiment, n: int, seed: int = 0):
    """Run ``n`` episodes with the reference and with the kernel from the same start."""
    scene = Scene.build(world, exp)
    runner = make_runner(scene)
    runs = []
    for chunk in (reference_chunk, runner):
        state = LearnerState.start(exp)
        state.rng = np.random.default_rng(seed)
        out = EpisodeBatch.empty(n, scene.max_steps)
        chunk(scene, exp, state, state.rng.random((n, scene.max_steps)), out)
        runs.append((state, out))
    return runs


def assert_agree(ref, fast) -> None:
    (s_ref, o_ref), (s_fast, o_fast) = ref, fast
    assert o_fast.n == o_ref.n
    for name in ("index", "steps", "positions", "velocities", "collided", "arrived"):
        np.testing.assert_array_equal(getattr(o_fast, name), getattr(o_ref, name), err_msg=name)
    for name in ("R", "R_time", "R_dist", "min_clearance"):
        np.testing.assert_allclose(getattr(o_fast, name), getattr(o_ref, name), rtol=1e-12, atol=1e-12, err_msg=name)
    for name in ("eligibility", "b_before", "b_after"):
        np.testing.assert_allclose(getattr(o_fast, name), getattr(o_ref, name), rtol=1e-9, atol=1e-9, err_msg=name)
    np.testing.assert_allclose(s_fast.b, s_ref.b, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(s_fast.grad, s_ref.grad, rtol=1e-9, atol=1e-9)
    assert s_fast.episode == s_ref.episode
    assert s_fast.baseline == pytest.approx(s_ref.baseline, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("name", ["fig1", "narrow_passage"])
def test_bundled_worlds_match_reference(name, seed):
    world = config.load_world(REPO / "worlds" / f"{name}.yaml")
    exp = experiment(epsilon=1e-3, seed=seed)  # a large step so that b moves within the test
    ref, fast = both(world, exp, 8, seed)
    assert_agree(ref, fast)
    assert ref[1].steps[:8].sum() > 8 * 10  # real episodes, not stuck at the start


@pytest.mark.parametrize("seed", [3, 4])
@pytest.mark.parametrize("doc", [SMALL, HALF], ids=["small", "half"])
def test_small_worlds_match_reference(doc, seed):
    world = config.parse(World, doc, "test")
    ref, fast = both(world, experiment(epsilon=1e-3), 25, seed)
    assert_agree(ref, fast)


def test_collisions_and_arrivals_are_exercised():
    ref, fast = both(small(), experiment(epsilon=1e-3), 30, seed=7)
    assert_agree(ref, fast)
    out = ref[1]
    assert out.collided.any() and out.arrived.any() and not out.arrived.all()


@pytest.mark.parametrize(
    "learning",
    [
        {"batch": 4},
        {"baseline": 5},
        {"clip_weights": True, "epsilon": 0.02, "weights": (0.1, 1.0, 1.0)},  # b1 is clipped at 0
        {"batch": 3, "baseline": 2, "clip_weights": True, "epsilon": 0.01},
    ],
    ids=["batch", "baseline", "clip", "all"],
)
def test_variants_match_reference(learning):
    learning = {"epsilon": 1e-3, **learning}
    clip_exercised = "weights" in learning
    ref, fast = both(small(), experiment(**learning), 24, seed=11)
    assert_agree(ref, fast)
    if clip_exercised:
        assert (ref[1].b_after[:24] == 0).any()


def test_robot_leaving_the_arena_uses_the_off_table_path():
    # b3 = 0: E_clsn has no effect, nothing keeps the robot inside the arena.
    world = small(start=[3, 3], goal=[57, 3], goal_radius=1, max_steps=30)
    ref, fast = both(world, experiment(weights=(1.0, 1.0, 0.0), temperature=40.0, epsilon=1e-4), 12, seed=5)
    assert_agree(ref, fast)
    pos = ref[1].positions
    assert (pos[..., 1] < 0).any() or (pos[..., 0] < 0).any()  # it did leave


def test_arrival_at_the_start_takes_no_step():
    ref, fast = both(small(goal=[7, 7], goal_radius=2), experiment(), 3)
    assert_agree(ref, fast)
    assert (fast[1].steps[:3] == 0).all() and fast[1].arrived[:3].all()


def test_chunking_does_not_matter():
    world, exp = small(), experiment(epsilon=1e-3, batch=2, baseline=3)
    scene = Scene.build(world, exp)
    runner = make_runner(scene)

    def go(sizes):
        state = LearnerState.start(exp)
        rows = []
        for n in sizes:
            out = EpisodeBatch.empty(n, scene.max_steps)
            runner(scene, exp, state, state.rng.random((n, scene.max_steps)), out)
            rows.append(out.copy())
        return state, rows

    one, (whole,) = go([60])
    three, parts = go([20, 20, 20])
    assert np.array_equal(one.b, three.b) and np.array_equal(one.grad, three.grad)
    assert one.episode == three.episode == 60 and one.baseline == three.baseline
    assert one.rng.bit_generator.state == three.rng.bit_generator.state
    for name in ("index", "steps", "positions", "collided", "R", "eligibility", "b_after"):
        joined = np.concatenate([getattr(p, name) for p in parts])
        assert np.array_equal(getattr(whole, name), joined), name


def test_segment_clearance_matches_geometry():
    scene = Scene.build(small(robot_radius=0.5), Experiment())
    r = make_runner(scene)
    geo = scene.geometry
    rng = np.random.default_rng(0)
    a = np.round(rng.uniform(-2, 62, (3000, 2)))
    b = a + np.round(rng.uniform(-8, 8, (3000, 2)))
    want = geo.segment_clearance(a, b)
    ar = r.arena
    obstacles = (ar.W, ar.H, r.robots.rho[0], ar.poly_x, ar.poly_y, ar.poly_off, ar.circles)
    got = np.array([segment_clearance(*p, *q, *obstacles) for p, q in zip(a, b, strict=True)])
    np.testing.assert_array_equal(got == 0, want == 0)  # collisions: exactly
    np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-13)
    assert (want == 0).sum() > 100 and (want > 0).sum() > 100


def test_compiled_exp_is_accurate():
    y = np.concatenate([np.linspace(0, step.EXP_CUT, 100_001), [np.inf] * 3])
    n = len(y)
    w = np.zeros(n)
    bits = np.zeros(n, np.int64)
    step.weights(y, 1.0, n, w, bits, bits.view(np.float64))
    np.testing.assert_allclose(w[:-3], np.exp(-y[:-3]), rtol=1e-15, atol=0)
    assert (w[-3:] == 0).all()


def test_untabulable_worlds_are_refused_with_the_reason_as_data():
    with pytest.raises(FastPathRefused) as err:
        make_runner(Scene.build(small(candidates={"v_max": 1, "step": 0.3}), Experiment()))
    assert err.value.refusal == Refusal(Reason.STEP_NOT_DYADIC, 0.3, (6.0, 6.0))
    with pytest.raises(FastPathRefused) as err:
        make_runner(Scene.build(small(start=[6.1, 6]), Experiment()))
    assert err.value.refusal == Refusal(Reason.START_NOT_DYADIC, 1.0, (6.1, 6.0))
    with pytest.raises(FastPathRefused) as err:
        big = small(arena={"width": 9000, "height": 9000}, goal=[8000, 8000])
        make_runner(Scene.build(big, Experiment()))
    assert err.value.refusal.reason is Reason.TABLE_TOO_LARGE
    assert err.value.refusal.cells == (9000 + 2 * 6 + 1) ** 2  # the arena's lattice and a margin of v_max
    assert isinstance(err.value, PathplanError)  # bad input: exit 2 where it reaches the CLI
    note = why_slow(err.value.refusal)
    assert "8.12e+07 cells" in note and "candidates.step" in note
    scene = Scene.build(small(), Experiment())
    runner = make_runner(scene)
    other = Scene.build(small(), Experiment())
    with pytest.raises(PathplanError, match="another scene"):
        runner(other, Experiment(), LearnerState.start(Experiment()), np.zeros((1, 40)), EpisodeBatch.empty(1, 40))


def test_kernel_is_cached_and_releases_the_gil():
    assert episodes.targetoptions.get("nogil") is True
    assert episodes._cache.__class__.__name__ != "NullCache"


@pytest.mark.parametrize("seed", [0, 1])
def test_thin_obstacles_between_lattice_points_match_reference(seed):
    # Every lattice point is off these obstacles, so E_clsn never sees them and a step
    # that crosses one is caught only by the exact segment check: a too loose Lipschitz
    # skip bound (say |v|/4 for |v|/2) misses collisions and overstates d_min.
    world = config.parse(World, THIN, "test")
    ref, fast = both(world, experiment(epsilon=1e-3, temperature=20.0), 30, seed)
    assert_agree(ref, fast)
    out = ref[1]
    assert out.collided[:30].sum() >= 5 and (out.min_clearance[:30] == 0).sum() >= 5


def test_segment_intersection_is_planar_compiled():
    from pathplan_cli import planar
    from pathplan_cli.fast import geometry

    assert geometry.segments_intersect.py_func is planar.segments_intersect
