"""``reward.team: goal`` (docs/model.md section 13, a variant): 0 after any robot-robot contact, else the
mean of the robots' ``c1 A_time(N_i) + c2 A_dist(d_i)`` with ``d_i`` the clearance to obstacles and walls
only; by hand, in the compiled loop against the reference, in the update, and in the environment."""

from __future__ import annotations

import numpy as np
import pytest
from runs_helpers import invoke
from test_env_team import check_same_episode, planner, play
from test_team_kernel import assert_agree

from pathplan_cli.config import Experiment, World, load_experiment, load_world, parse
from pathplan_cli.core.team import TeamScene, team_rollout
from pathplan_cli.env import parallel_env
from pathplan_cli.fast import make_runner
from pathplan_cli.learn.reinforce import LearnerState, run

W, H = 40.0, 20.0


def lanes(ya: float, yb: float) -> World:
    """Robot a from x = 5 to 32 at height ``ya``, b from 35 to 8 at ``yb``, radius 1, in an empty W x H arena."""
    robots = [
        {"name": "a", "start": [5, ya], "goal": [32, ya], "initial_velocity": [3, 0], "robot_radius": 1},
        {"name": "b", "start": [35, yb], "goal": [8, yb], "initial_velocity": [-3, 0], "robot_radius": 1},
    ]
    data = {"arena": {"width": W, "height": H}, "candidates": {"v_max": 3, "step": 1}, "max_steps": 20}
    return parse(World, {**data, "robots": robots}, "lanes.yaml")


def experiment(team: str, **learning) -> Experiment:
    data = {"objective": {"L": 3, "interaction": {"repulsion": {"weight": 0.0}}}, "reward": {"team": team}}
    return parse(Experiment, {**data, "learning": learning}, "e.yaml")


def wall_clearance(path: np.ndarray, w: float = W, h: float = H) -> float:
    """A radius-1 disc's clearance to the walls of an empty ``w x h`` arena along ``path``: each wall's
    distance is linear along a straight step, so its minimum over the path is at a vertex."""
    x, y = path[:, 0], path[:, 1]
    return float(np.min(np.minimum(np.minimum(x, w - x), np.minimum(y, h - y)))) - 1.0


def a_time(n: int) -> float:  # the default A_time: 10 up to 20 steps, 0 at 50
    return 10.0 if n <= 20 else max(0.0, 10.0 * (50 - n) / 30)


def a_dist(d: float) -> float:  # the default A_dist: rising from 0 to 10 at 15
    return min(10.0, 10.0 * d / 15)


def test_two_robots_passing_without_contact_score_their_obstacle_clearance_only():
    # lanes 3 apart: b_rep = 0, E_clsn flat (Dist >= L), both go straight at 3 a step and arrive at t = 9;
    # their discs pass with a gap of 1, the walls stay 4 away (x = 5 at the start, radius 1)
    ep = team_rollout(*_scene(lanes(8.5, 11.5), "goal"))
    assert ep.pair_collisions == () and [r.arrival_time for r in ep.robots] == [9, 9]
    assert ep.min_robot_distance == 3.0  # the gap 1 that mean would score instead of 4
    for rob in ep.robots:
        d = wall_clearance(rob.positions)
        assert d == 4.0
        assert rob.R_dist == a_dist(d) and rob.R == 0.5 * 10 + 0.5 * a_dist(d)
    assert (ep.R, ep.R_time, ep.R_dist) == pytest.approx((5 + 0.5 * a_dist(4), 10.0, a_dist(4)), rel=1e-15)
    mean = team_rollout(*_scene(lanes(8.5, 11.5), "mean"))  # the default scores the gap: A_dist(1)
    assert mean.R == pytest.approx(5 + 0.5 * a_dist(1.0), rel=1e-15)


def test_a_robot_robot_contact_makes_the_team_reward_0():
    # head on in one lane (b_rep = 0): they meet at t = 5 and 6 and both arrive at t = 9 with the walls 4
    # away; the robots' parts are those of the pass above, the team's R is 0
    ep = team_rollout(*_scene(lanes(10, 10), "goal"))
    assert [t for _, _, t in ep.pair_collisions] == [5, 6] and [r.arrival_time for r in ep.robots] == [9, 9]
    assert [r.R for r in ep.robots] == [5 + 0.5 * a_dist(4)] * 2
    assert (ep.R, ep.R_time, ep.R_dist) == (0.0, 0.0, 0.0)
    mean = team_rollout(*_scene(lanes(10, 10), "mean"))  # mean: arriving and colliding is worth c1 A_time
    assert mean.R == 5.0


def _scene(world: World, team: str):
    exp = experiment(team)
    return TeamScene.build(world, exp), np.array(exp.objective.initial_weights()), 5.0, exp.reward


@pytest.mark.parametrize(("world", "n"), [("team_swap", 48), ("team_crossing", 20)])
def test_the_compiled_loop_matches_the_reference_with_learning(world, n):
    exp = load_experiment("team_goal")
    data = exp.model_dump(mode="json")
    data["learning"] = {"epsilon": 1e-3, "seed": 3, "clip_weights": True}
    exp = parse(Experiment, data, "e")
    assert exp.reward.team == "goal"
    rows = assert_agree(TeamScene.build(load_world(world), exp), exp, n, chunk=8)
    contact = np.concatenate([r.pair_collided[: r.n].any(axis=(1, 2)) for r in rows])
    R = np.concatenate([r.R[: r.n] for r in rows])
    parts = np.concatenate([r.robot_R[: r.n].mean(axis=1) for r in rows])
    assert contact.any() and (~contact).any()  # the comparison saw both kinds of episode
    assert (R[contact] == 0).all() and (parts[contact] > 0).all()  # robots scored, the team not
    np.testing.assert_allclose(R[~contact], parts[~contact], rtol=1e-12)
    assert not np.array_equal(rows[-1].b_after[-1], rows[0].b_before[0])


def test_the_update_is_eq_16_with_the_goal_reward():
    # one episode at a time, at T = 5 the robots wander: R by hand from the logged paths, then
    # b_after = b_before + eps R e (batch 1, no baseline); an episode with a contact leaves b alone
    world = lanes(8.5, 11.5)
    exp = experiment("goal", epsilon=1e-3, seed=0)
    team = TeamScene.build(world, exp)
    rows = []
    run(team, exp, LearnerState.start(exp), 40, runner=make_runner(team), chunk=40,
        on_chunk=lambda batch, _s: rows.append(batch.copy()))  # fmt: skip
    (batch,) = rows
    seen = set()
    for e in range(batch.n):
        contact = bool(batch.pair_collided[e].any())
        parts = []
        for i in range(2):
            n = batch.robot_steps[e, i]
            d = wall_clearance(batch.robot_positions[e, i, : n + 1])
            parts.append(0.5 * (a_time(n) if batch.robot_arrived[e, i] else 0.0) + 0.5 * a_dist(max(d, 0.0)))
        R = 0.0 if contact else sum(parts) / 2
        assert batch.R[e] == pytest.approx(R, rel=1e-12, abs=1e-12)
        expect = batch.b_before[e] + 1e-3 * R * batch.eligibility[e]
        np.testing.assert_allclose(batch.b_after[e], expect, rtol=1e-12, atol=1e-15)
        seen.add(contact)
    assert seen == {True, False}


@pytest.mark.parametrize("seed", [0, 4])  # on team_swap: no contact; a contact after which both arrive
def test_the_environment_gives_the_rollouts_goal_reward(seed):
    env = parallel_env(world="team_swap", experiment="team_goal")
    b = np.array(env.experiment.objective.initial_weights())
    u = np.random.default_rng(seed).random(env.team.draws)
    ep = team_rollout(env.team, b, env.experiment.policy.temperature, env.experiment.reward, u)
    assert bool(ep.pair_collisions) == (ep.R == 0.0) == (seed == 4)
    check_same_episode(env, ep, *play(env, planner(env, b, u)))


def test_orca_scores_the_same_goal_reward():
    pytest.importorskip("pyrvo")
    from pathplan_cli.baselines.orca import Orca

    a = {"name": "east", "start": [10, 20], "goal": [50, 20], "goal_radius": 1, "robot_radius": 1}
    b = {"name": "west", "start": [50, 20], "goal": [10, 20], "goal_radius": 1, "robot_radius": 1}
    data = {"arena": {"width": 60, "height": 60}, "candidates": {"v_max": 3, "step": 1}, "max_steps": 60}
    w = parse(World, {**data, "robots": [a, b]}, "free.yaml")  # head on in free space: ORCA passes, no contact
    ep = Orca(w, experiment("goal")).episode(None)
    mean = Orca(w, experiment("mean")).episode(None)
    assert ep.pair_collisions == () and ep.arrived and ep.min_robot_distance < 2 + 9  # the gap below the walls'
    parts = [0.5 * a_time(r.arrival_time) + 0.5 * a_dist(wall_clearance(r.positions, 60, 60)) for r in ep.robots]
    assert [r.R for r in ep.robots] == pytest.approx(parts, rel=1e-12)
    assert ep.R == pytest.approx(sum(parts) / 2, rel=1e-12) and ep.R > mean.R


def test_plan_says_what_the_goal_team_R_is():
    res = invoke("plan", "worlds/teams/team_swap.yaml", "-e", "experiments/team_goal.yaml", "-d")
    assert res.exit_code == 0, res.output
    assert "team R (0 on a robot-robot contact" in " ".join(res.output.split()), res.output
