"""The predictive repulsion (``repulsion.predict``, docs/model.md section 13, a variant not in the paper):
its eligibility, a head-on case by hand, the compiled loop against the reference, and its pruning."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from runs_helpers import SMALL
from test_env_team import check_same_episode, planner, play
from test_team import central_difference, robot, team_experiment, team_world
from test_team_kernel import assert_agree

from pathplan_cli.config import Experiment, World, load_experiment, load_world, parse
from pathplan_cli.core.interaction import closest_approach
from pathplan_cli.core.objective import Scene
from pathplan_cli.core.team import TeamScene, team_rollout
from pathplan_cli.env import parallel_env
from pathplan_cli.fast import make_runner, step


def predicted_steps(team: TeamScene, ep, t: int) -> np.ndarray:
    """Each robot's step at ``t`` if it keeps its last velocity (``v_0`` at ``t = 0``), 0 once arrived."""
    out = np.zeros((team.size, 2))
    for j, rob in enumerate(ep.robots):
        if t < rob.steps:
            out[j] = rob.velocities[t - 1] if t > 0 else team.robots[j].v0
    return out


def log_joint_policy(team: TeamScene, ep, b: np.ndarray, T: float) -> float:
    """``ln pi`` of the recorded joint trajectory at weights ``b``, the states replayed from the record."""
    total = 0.0
    for t in range(ep.steps):
        positions = np.array([rob.positions[min(t, rob.steps)] for rob in ep.robots])
        ahead = predicted_steps(team, ep, t)
        for i, rob in enumerate(ep.robots):
            if t >= rob.steps:
                continue
            v_prev = rob.velocities[t - 1] if t > 0 else team.robots[i].v0
            e_v = team.terms(i, positions[i], v_prev, positions, ahead) @ b
            k = int(np.flatnonzero((team.candidates == rob.velocities[t]).all(axis=1))[0])
            z = -(e_v - e_v.min()) / T
            total += z[k] - np.log(np.exp(z).sum())
    return total


def test_predictive_eligibility_is_the_gradient_of_the_log_joint_policy():
    w = load_world("team_together")
    inter = {"repulsion": {"L_rr": 4, "predict": True}, "attraction": {"d_0": 4}}
    exp = parse(Experiment, {"objective": {"L": 3, "interaction": inter}}, "e")
    team = TeamScene.build(w, exp)
    assert team.predict
    b = np.array([1.0, 0.8, 1.2, 0.5, 0.05])
    T = 5.0
    ep = team_rollout(team, b, T, exp.reward, np.random.default_rng(4).random(team.draws))
    assert ep.steps > 10 and np.abs(ep.eligibility[3:]).min() > 1e-3  # the interaction columns matter
    np.testing.assert_allclose(
        ep.eligibility, central_difference(team, ep, b, T, log_joint_policy), rtol=1e-5, atol=1e-6
    )


def test_head_on_the_predictive_repulsion_slows_down_where_the_plain_one_collides():
    # tests/test_team.py: a (5,5) -> (30,5) and b (35,5) -> (10,5), both at 3 a step, b_rep = 1, L_rr = 5:
    # the plain repulsion steps 3 to 17 and 23 at t = 4 and both reach 20 at t = 5 (contacts at steps 5, 6).
    w = team_world(
        robot("a", [5, 5], [30, 5], initial_velocity=[3, 0]), robot("b", [35, 5], [10, 5], initial_velocity=[-3, 0])
    )
    plain = team_experiment(repulsion={"weight": 1.0, "L_rr": 5})
    exp = team_experiment(repulsion={"weight": 1.0, "L_rr": 5, "predict": True})
    b = np.array(exp.objective.initial_weights())
    assert team_rollout(TeamScene.build(w, plain), b, 5.0, plain.reward).pair_collisions == ((0, 1, 5), (0, 1, 6))
    team = TeamScene.build(w, exp)
    # at t = 3, a at 14 and b at 26 (12 apart), b predicted to 23. E_clsn is -9 throughout (Dist 4 > L = 3).
    # v = (3, 0): E_goal -9, E_smth 0; closest approach at s = 1, 23 - 17 = 6, gap 4: E_rep -16; E_v -34
    #   (the plain term sees 26 - 17 - 2 = 7 > L_rr: -25, E_v -43, the best, and steps 3).
    # v = (2, 0): E_goal -4, E_smth 1; 23 - 16 = 7, gap 5: E_rep -25; E_v -37, the best of all.
    r, ahead = np.array([14.0, 5.0]), np.array([[3.0, 0.0], [-3.0, 0.0]])
    E = team.terms(0, r, np.array([3.0, 0.0]), np.array([r, [26.0, 5.0]]), ahead)
    k3, k2 = (int(np.flatnonzero((team.candidates == v).all(axis=1))[0]) for v in ([3, 0], [2, 0]))
    assert E[k3].tolist() == [-9.0, 0.0, -9.0, -16.0] and E[k2].tolist() == [-4.0, 1.0, -9.0, -25.0]
    assert (E @ b).min() == -37.0 and int(np.argmin(E @ b)) == k2
    ep = team_rollout(team, b, 5.0, exp.reward)
    assert [p.tolist() for p in ep.robots[0].positions[:5]] == [[5, 5], [8, 5], [11, 5], [14, 5], [16, 5]]
    assert [p.tolist() for p in ep.robots[1].positions[:5]] == [[35, 5], [32, 5], [29, 5], [26, 5], [24, 5]]
    assert ep.pair_collisions == () and ep.min_robot_distance > 2.0


def test_a_candidate_that_meets_the_other_on_its_course_scores_D_rr():
    # i (radius 1) at (5, 5) steps (3, 0) to (8, 5); j (radius 1) at (10, 6) keeps (-4, 0) to (6, 6).
    # Their difference runs (-5, -1) -> (2, -1): it passes (0, -1), 1 from the origin, so the discs
    # overlap (gap 1 - 2 = -1): D_rr. Against j where it is, or where it will be, the end point is
    # sqrt(5) = 2.236 away (gap 0.236 > 0): neither distance would see it.
    w = team_world(robot("a", [5, 5], [30, 5]), robot("b", [10, 6], [2, 6]))
    exp = team_experiment(repulsion={"L_rr": 5, "predict": True})
    team = TeamScene.build(w, exp)
    plain = TeamScene.build(w, team_experiment(repulsion={"L_rr": 5}))
    r, positions, ahead = np.array([5.0, 5.0]), np.array([[5.0, 5.0], [10.0, 6.0]]), np.array([[0.0, 0], [-4, 0]])
    k = int(np.flatnonzero((team.candidates == [3, 0]).all(axis=1))[0])
    assert closest_approach((5, 5), (8, 5), (10, 6), (6, 6)) == 1.0
    assert team.terms(0, r, np.zeros(2), positions, ahead)[k, 3] == 1e5
    assert plain.terms(0, r, np.zeros(2), positions)[k, 3] == pytest.approx(-((5**0.5 - 2) ** 2))


@pytest.mark.parametrize(("world", "n"), [("team_swap", 48), ("team_crossing", 20)])
def test_compiled_predictive_team_matches_the_reference_with_learning(world, n):
    exp = load_experiment("experiments/team_predict.yaml")
    exp = parse(Experiment, {**exp.model_dump(mode="json"), "learning": {"epsilon": 1e-3, "seed": 3}}, "e")
    team = TeamScene.build(load_world(world), exp)
    assert team.predict
    rows = assert_agree(team, exp, n, chunk=8)
    assert not np.array_equal(rows[-1].b_after[-1], rows[0].b_before[0])  # learning moved b


def test_the_pruned_predictive_repulsion_equals_the_unpruned_one():
    cand = make_runner(Scene.build(parse(World, yaml.safe_load(SMALL), "w"), Experiment())).candidates  # v_max 4
    K, R, L_rr, D_rr = len(cand.vx), 6, 3.0, 1e5
    rng = np.random.default_rng(5)
    Erep, full, Eatt = np.zeros(K), np.zeros(K), np.zeros(K)
    visited, near = [], 0
    for _ in range(400):
        px, py = rng.integers(0, 30, R).astype(float), rng.integers(0, 30, R).astype(float)
        ux, uy = rng.integers(-4, 5, R).astype(float), rng.integers(-4, 5, R).astype(float)
        rho = rng.choice([0.0, 0.5, 1.0], R)
        n = step.interaction(0, px[0], py[0], px, py, ux, uy, rho, np.array([1.0, L_rr, D_rr, 0, 4.0, 1]), cand,
                             Erep, Eatt)  # fmt: skip
        # the unpruned evaluation: the attraction's branch visits every robot and candidate (weight 0 or not)
        step.interaction(0, px[0], py[0], px, py, ux, uy, rho, np.array([1.0, L_rr, D_rr, 1, 4.0, 1]), cand, full, Eatt)
        np.testing.assert_array_equal(Erep, full)
        near += int((full > -L_rr * L_rr).sum())
        visited.append(n)
    assert near > 1000 and np.mean(visited) < R - 1  # many candidates within reach, and robots skipped


def test_the_pettingzoo_env_sees_the_predictive_term():
    # agents taking the planner's draws reproduce team_rollout, and each step's info["terms"] is the term
    # matrix replayed from the record with the predicted steps of predicted_steps (not the plain term)
    env = parallel_env(world="team_swap", experiment="experiments/team_predict.yaml")
    e, team = env.experiment, env.team
    b = np.array(e.objective.initial_weights())
    u = np.random.default_rng(2).random(team.draws)
    ep = team_rollout(team, b, e.policy.temperature, e.reward, uniforms=u)
    seen = []
    choose = planner(env, b, u)
    plain = TeamScene.build(env.world, plain_of(e))

    def watch(infos):
        t = next(iter(infos.values()))["t"]
        positions = np.array([rob.positions[min(t, rob.steps)] for rob in ep.robots])
        for a in env.agents:
            i = env.possible_agents.index(a)
            v_prev = ep.robots[i].velocities[t - 1] if t > 0 else team.robots[i].v0
            E = team.terms(i, positions[i], v_prev, positions, predicted_steps(team, ep, t))
            np.testing.assert_array_equal(infos[a]["terms"], E)
            seen.append(not np.array_equal(E, plain.terms(i, positions[i], v_prev, positions)))
        return choose(infos)

    check_same_episode(env, ep, *play(env, watch))
    assert any(seen)  # the predictive term differs from the plain one on some steps


def plain_of(exp: Experiment) -> Experiment:
    data = exp.model_dump(mode="json")
    data["objective"]["interaction"]["repulsion"]["predict"] = False
    return parse(Experiment, data, "plain")
