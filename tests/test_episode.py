"""Rollouts: reproducibility, arrival, collisions and clearance on worlds small
enough to work out by hand, and the episode's eligibility as a gradient."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import make_world

from pathplan_cli import config
from pathplan_cli.config import Experiment, Reward
from pathplan_cli.core.objective import Scene, energy
from pathplan_cli.core.policy import boltzmann_weights, sample
from pathplan_cli.core.team import rollout

GOAL_ONLY = np.array([1.0, 0.0, 0.0])  # b = (1, 0, 0): walk straight at the goal


def corridor_scene(obstacles=(), **changes) -> Scene:
    """A 20 x 20 room, start (5, 10), goal (15, 10), the five unit moves as candidates.

    With b = (1, 0, 0) the robot steps (1, 0) ten times: (1, 0) is the only
    candidate with G < 0 (G = -1), so r_t = (5 + t, 10) and N = 10.
    """
    data = dict(
        arena={"width": 20, "height": 20},
        start=[5, 10],
        goal=[15, 10],
        goal_radius=0.5,
        candidates={"v_max": 1, "step": 1},
        max_steps=30,
        obstacles=list(obstacles),
    )
    data.update(changes)
    return Scene.build(make_world(**data), Experiment())


# A sliver 0.1 wide at y = 10 (x in [10.45, 10.55]), between the lattice points
# (10, 10) and (11, 10): both are clear, the step between them is not.
SLIVER = {"type": "polygon", "vertices": [[10.4, 5], [10.6, 5], [10.5, 15]]}


def test_hand_worked_corridor_without_obstacles():
    ep = rollout(corridor_scene(), GOAL_ONLY, 5.0, Reward())
    expected = np.array([[5 + t, 10] for t in range(11)], dtype=float)
    assert np.array_equal(ep.positions, expected)
    assert np.array_equal(ep.velocities, np.tile([1.0, 0.0], (10, 1)))
    assert ep.arrived and ep.arrival_time == 10 and ep.steps == 10
    assert ep.collision_steps == ()
    # the path stays 5 from the walls x = 0 (at the start) and x = 20 (at the goal)
    assert ep.min_clearance == pytest.approx(5.0)
    # R_time = A(10) = 10; R_dist = A(5) = 10 * 5 / 15
    assert (ep.R_time, ep.R_dist) == pytest.approx((10.0, 10 / 3))
    assert ep.R == pytest.approx(0.5 * 10 + 0.5 * 10 / 3)
    # the chosen terms by hand: G = -1 every step; E_smth = 1 at the start, then 0
    assert np.allclose(ep.terms[:, 0], -1.0)
    assert ep.terms[:, 1].tolist() == [1.0] + [0.0] * 9
    assert np.allclose(ep.energy, -1.0)


def test_collision_recorded_at_time_of_segment():
    scene = corridor_scene([SLIVER])
    geo = scene.geometry
    assert (geo.dist(np.array([[5 + t, 10] for t in range(11)], float)) > 0.4).all()
    ep = rollout(scene, GOAL_ONLY, 5.0, Reward())
    assert np.array_equal(ep.positions[:, 0], np.arange(5, 16, dtype=float))
    # r_5 = (10, 10) -> r_6 = (11, 10) crosses the sliver: a collision "at time 6"
    assert ep.positions[5].tolist() == [10, 10] and ep.positions[6].tolist() == [11, 10]
    assert ep.collision_steps == (6,)
    assert ep.min_clearance == 0.0
    # the robot carries on and arrives; the collision costs all of R_dist
    assert ep.arrived and ep.arrival_time == 10
    assert (ep.R, ep.R_time, ep.R_dist) == pytest.approx((5.0, 10.0, 0.0))


def test_collisions_and_min_clearance_agree_with_segment_geometry():
    world = config.load_world("fig1")
    scene = Scene.build(world, config.load_experiment("paper"))
    geo = scene.geometry
    for b in ([1.0, 1.0, 1.0], [1.0, 1.0, 3.0], [0.5, 1.0, 0.2]):
        ep = rollout(scene, np.array(b), 5.0, Reward())
        seg = geo.segment_clearance(ep.positions[:-1], ep.positions[1:])
        assert ep.min_clearance == seg.min()
        hits = tuple(int(t) + 1 for t in np.flatnonzero(seg <= 0))
        assert ep.collision_steps == hits
        assert (ep.min_clearance == 0) == bool(hits)


def test_timeout():
    ep = rollout(corridor_scene(max_steps=4), GOAL_ONLY, 5.0, Reward())
    assert ep.steps == 4 and not ep.arrived and ep.arrival_time is None
    assert ep.positions[-1].tolist() == [9, 10]
    assert ep.R_time == 0.0
    assert ep.R == pytest.approx(0.5 * ep.R_dist)


def test_start_at_goal_gives_zero_steps():
    ep = rollout(corridor_scene(start=[15, 10.3]), GOAL_ONLY, 5.0, Reward())
    assert ep.steps == 0 and ep.arrived and ep.arrival_time == 0
    assert ep.positions.tolist() == [[15, 10.3]]
    assert ep.velocities.shape == (0, 2) and ep.terms.shape == (0, 3)
    assert ep.collision_steps == ()
    assert ep.eligibility.tolist() == [0.0, 0.0, 0.0]
    assert ep.min_clearance == pytest.approx(5.0)  # Dist(start): 5 from the wall x = 20
    assert ep.R_time == 10.0  # A_time(0)


def test_arrival_ends_the_episode():
    world = config.load_world("fig1")
    scene = Scene.build(world, config.load_experiment("paper"))
    for u in (None, np.random.default_rng(1).random(world.max_steps)):
        ep = rollout(scene, np.ones(3), 5.0, Reward(), u)
        assert ep.arrived
        d = np.hypot(*(ep.positions - scene.goal).T)
        assert d[-1] <= scene.goal_radius
        assert (d[:-1] > scene.goal_radius).all()
        assert ep.arrival_time == ep.steps == len(ep.positions) - 1


def _fields(ep) -> dict:
    s = ep.summary()
    s["terms"] = ep.terms.tolist()
    s["prob"] = ep.prob.tolist()
    s["alt"] = ep.alt_velocity.tolist()
    return s


def test_deterministic_rollout_is_reproducible():
    world = config.load_world("fig1")
    exp = config.load_experiment("paper")
    a = rollout(Scene.build(world, exp), np.ones(3), 5.0, exp.reward)
    b = rollout(Scene.build(world, exp), np.ones(3), 5.0, exp.reward)
    assert _fields(a) == _fields(b)
    # argmin does not depend on the temperature; only prob and eligibility do
    c = rollout(Scene.build(world, exp), np.ones(3), 50.0, exp.reward)
    assert np.array_equal(a.positions, c.positions)
    # scaling all weights together leaves the deterministic path unchanged (docs/model.md)
    d = rollout(Scene.build(world, exp), np.full(3, 4.0), 5.0, exp.reward)
    assert np.array_equal(a.positions, d.positions)


def test_stochastic_rollout_reproducible_per_seed():
    world = config.load_world("fig1")
    exp = config.load_experiment("paper")
    scene = Scene.build(world, exp)
    T = 5.0

    def run(seed):
        u = np.random.default_rng(seed).random(world.max_steps)
        return rollout(scene, np.ones(3), T, exp.reward, u)

    assert _fields(run(3)) == _fields(run(3))
    paths = {tuple(map(tuple, run(s).positions.tolist())) for s in (1, 2, 3)}
    assert len(paths) == 3  # other seeds, other paths


def test_stochastic_rollout_follows_its_uniforms():
    """Replay: step t draws candidate sample(w_t, u[t]); uniforms after arrival are unused."""
    world = config.load_world("fig1")
    exp = config.load_experiment("paper")
    scene = Scene.build(world, exp)
    b = np.array([1.0, 0.8, 1.2])
    T = 5.0
    u = np.random.default_rng(99).random(world.max_steps)
    ep = rollout(scene, b, T, exp.reward, u)
    v_prev = scene.v0
    for t in range(ep.steps):
        E = scene.terms(ep.positions[t], v_prev)
        w = boltzmann_weights(energy(E, b), T)
        i = sample(w, u[t])
        assert ep.velocities[t].tolist() == scene.candidates[i].tolist()
        assert ep.prob[t] == pytest.approx(w[i] / w.sum())
        assert ep.terms[t].tolist() == E[i].tolist()
        v_prev = ep.velocities[t]
    u2 = u.copy()
    u2[ep.steps :] = 0.999
    assert _fields(rollout(scene, b, T, exp.reward, u2)) == _fields(ep)
    # at a tiny temperature sampling collapses to argmin whatever the uniforms
    det = rollout(corridor_scene(), GOAL_ONLY, 1e-6, Reward())
    sto = rollout(corridor_scene(), GOAL_ONLY, 1e-6, Reward(), np.random.default_rng(0).random(30))
    assert np.array_equal(det.positions, sto.positions)


def test_alternative_is_the_best_other_candidate():
    world = config.load_world("fig1")
    scene = Scene.build(world, config.load_experiment("paper"))
    ep = rollout(scene, np.ones(3), 5.0, Reward())
    assert (ep.alt_energy >= ep.energy).all()  # deterministic: the chosen one is the best
    assert (np.abs(ep.alt_velocity - ep.velocities).sum(axis=1) > 0).all()
    v_prev = scene.v0
    for t in range(ep.steps):
        e_v = energy(scene.terms(ep.positions[t], v_prev), np.ones(3))
        assert ep.alt_energy[t] == np.sort(e_v)[1]
        v_prev = ep.velocities[t]


def test_episode_eligibility_is_gradient_of_path_log_probability():
    """sum_t e_k(t) = d/db_k sum_t ln pi_b(v_t | r_t, v_{t-1}) along the recorded path."""
    world = make_world(
        start=[30, 30],
        goal=[85, 80],
        max_steps=40,
        obstacles=[{"type": "circle", "center": [55, 55], "radius": 8}],
    )
    scene = Scene.build(world, Experiment())
    b = np.array([1.0, 0.9, 1.1])
    T = 40.0  # a soft policy, so that every chosen step has a smooth ln pi
    u = np.random.default_rng(8).random(world.max_steps)
    ep = rollout(scene, b, T, Reward(), u)
    assert ep.steps > 3
    terms = []
    v_prev = scene.v0
    chosen = []
    for t in range(ep.steps):
        terms.append(scene.terms(ep.positions[t], v_prev))
        chosen.append(int(np.flatnonzero((scene.candidates == ep.velocities[t]).all(axis=1))[0]))
        v_prev = ep.velocities[t]

    def log_p(bb):
        total = 0.0
        for E, i in zip(terms, chosen, strict=True):
            x = -(E @ bb) / T
            m = x.max()
            total += x[i] - (m + math.log(np.exp(x - m).sum()))
        return total

    h = 1e-5
    fd = np.array([(log_p(b + h * np.eye(3)[k]) - log_p(b - h * np.eye(3)[k])) / (2 * h) for k in range(3)])
    assert np.allclose(ep.eligibility, fd, rtol=1e-6, atol=1e-8), (ep.eligibility, fd)
    assert math.exp(log_p(b)) == pytest.approx(float(np.prod(ep.prob)), rel=1e-9)


def test_initial_velocity_enters_the_first_smoothness_term():
    ep = rollout(corridor_scene(initial_velocity=[0, 1]), GOAL_ONLY, 5.0, Reward())
    assert ep.terms[0, 1] == pytest.approx(2.0)  # |(1, 0) - (0, 1)|^2
