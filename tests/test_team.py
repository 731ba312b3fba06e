"""Several robots (docs/model.md section 13): the world format, the interaction terms,
the team episode, its eligibility, and one robot as a team of one, bit for bit."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml
from runs_helpers import SMALL, invoke, refused

from pathplan_cli.config import Experiment, World, load_experiment, load_world, parse
from pathplan_cli.config.limits import MAX_ROBOTS
from pathplan_cli.core.interaction import attraction_term, closest_approach, repulsion_term
from pathplan_cli.core.objective import Scene
from pathplan_cli.core.team import TeamScene, rollout, team_rollout
from pathplan_cli.errors import PathplanError
from pathplan_cli.learn.reinforce import LearnerState, reference_chunk, run

ARENA = {"arena": {"width": 40, "height": 10}, "candidates": {"v_max": 3, "step": 1}, "max_steps": 20}


def robot(name, start, goal, **kw):
    return {"name": name, "start": start, "goal": goal, "robot_radius": 1, **kw}


def team_world(*robots, **extra) -> World:
    return parse(World, {**ARENA, "robots": list(robots), **extra}, "team.yaml")


def team_experiment(**interaction) -> Experiment:
    return parse(Experiment, {"objective": {"L": 3, "interaction": interaction}}, "team-exp.yaml")


# ------------------------------------------------------------------ world format
@pytest.mark.parametrize(
    "robots, words",
    [
        ([robot("a", [5, 5], [30, 5]), robot("b", [6.5, 5], [10, 5])], ["robots[1].start", "overlaps"]),
        (
            [robot("a", [5, 5], [30, 5], goal_radius=0), robot("b", [35, 5], [31, 5], goal_radius=0)],
            ["robots[1].goal", "overlaps", "cannot both arrive"],
        ),
        ([robot("a", [5, 5], [30, 5]), robot("a", [35, 5], [10, 5])], ["robots[1].name", "already"]),
        ([robot("a", [5, 5], [30, 5]), robot("b", [35, 9.5], [10, 5])], ["robots[1].start", "wall"]),
        ([robot(f"r{i}", [1.5 + 2.1 * i, 3], [1.5 + 2.1 * i, 7]) for i in range(MAX_ROBOTS + 1)], ["robots", "16"]),
        ([], ["robots"]),
    ],
)
def test_bad_teams_are_refused_naming_the_field(robots, words):
    with pytest.raises(PathplanError) as err:
        team_world(*robots)
    for w in words:
        assert w in str(err.value), str(err.value)


def test_a_goal_on_another_robots_start_is_allowed(tmp_path):
    """The swap: each robot's goal is the other's start, which it has left by the time it arrives."""
    doc = {**ARENA, "robots": [robot("a", [5, 5], [35, 5]), robot("b", [35, 5], [5, 5])]}
    assert team_world(*doc["robots"]).robots[0].goal == (35, 5)
    (tmp_path / "swap.yaml").write_text(yaml.safe_dump(doc))
    res = invoke("plan", tmp_path / "swap.yaml", "-e", "team", "--deterministic", "--json")
    assert res.exit_code == 0, res.output
    assert [r["trajectory"][0] for r in json.loads(res.stdout)["robots"]] == [[5, 5], [35, 5]]


@pytest.mark.parametrize(
    "apart, goal_radius, refused", [(1.0, 0.5, True), (1.01, 0.5, False), (0.0, 1.0, True), (0.0, 1.01, False)]
)
def test_two_goals_are_refused_only_if_both_robots_cannot_arrive(apart, goal_radius, refused):
    # radii 1 + 1: two robots touch within 2; arrived in their goal discs they can be at most
    # apart + 2 * goal_radius from each other: 2 (refused), or just over 2 (allowed)
    a = robot("a", [5, 5], [20, 5], goal_radius=goal_radius)
    b = robot("b", [35, 5], [20 + apart, 5], goal_radius=goal_radius)
    if refused:
        with pytest.raises(PathplanError, match=r"robots\[1\]\.goal.*cannot both arrive"):
            team_world(a, b)
    else:
        assert team_world(a, b).robots[1].goal == (20 + apart, 5)


def test_a_team_and_a_top_level_start_are_refused():
    with pytest.raises(PathplanError, match="`start`: give either `robots`"):
        team_world(robot("a", [5, 5], [30, 5]), start=[2, 2])


def test_point_robots_may_start_close_but_not_on_each_other():
    team_world(robot("a", [5, 5], [30, 5], robot_radius=0), robot("b", [5.5, 5], [35, 5], robot_radius=0))
    with pytest.raises(PathplanError, match="overlaps"):
        team_world(robot("a", [5, 5], [30, 5], robot_radius=0), robot("b", [5, 5], [35, 5], robot_radius=0))


@pytest.mark.parametrize(
    "interaction, field",
    [
        ({"repulsion": {"L_rr": 0}}, "objective.interaction.repulsion.L_rr"),
        ({"repulsion": {"D_rr": -1}}, "objective.interaction.repulsion.D_rr"),
        ({"repulsion": {"weight": 1e7}}, "objective.interaction.repulsion.weight"),
        ({"attraction": {"d_0": -0.5}}, "objective.interaction.attraction.d_0"),
        ({"attraction": {"range": 3}}, "objective.interaction.attraction.range"),
    ],
)
def test_interaction_constants_out_of_range_are_refused(interaction, field):
    with pytest.raises(PathplanError, match=field.replace(".", r"\.")):
        parse(Experiment, {"objective": {"interaction": interaction}}, "e.yaml")


def test_a_bad_team_world_exits_2_on_the_command_line(tmp_path):
    bad = {**ARENA, "robots": [robot("a", [5, 5], [30, 5]), robot("b", [6, 5], [10, 5])]}
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(bad))
    refused(invoke("plan", path), "bad.yaml", "robots[1].start", "overlaps")


def test_a_team_world_round_trips_and_a_classic_one_is_unchanged():
    w = team_world(robot("a", [5, 5], [30, 5]), robot("b", [35, 5], [10, 5]))
    data = w.model_dump(mode="json")
    assert "start" not in data and len(data["robots"]) == 2
    assert parse(World, data, "again") == w
    assert w.start == (5.0, 5.0)  # the top-level fields are robot 0's
    classic = parse(World, yaml.safe_load(SMALL), "small")
    assert "robots" not in classic.model_dump() and classic.team[0].start == classic.start
    assert "interaction" not in Experiment().model_dump() and "team" not in Experiment().model_dump()["reward"]


# ------------------------------------------------------------- interaction terms
def test_closest_approach_by_hand():
    # head-on along parallel lines 1 apart: they pass at the midpoint of the step, 1 apart
    assert closest_approach((0, 0), (4, 0), (4, 1), (0, 1)) == pytest.approx(1.0)
    # same velocity: the distance never changes
    assert closest_approach((0, 0), (3, 4), (5, 0), (8, 4)) == pytest.approx(5.0)
    # one stands still at (2, 2), the other passes (0, 0) -> (4, 0): 2 at s = 1/2
    assert closest_approach((0, 0), (4, 0), (2, 2), (2, 2)) == pytest.approx(2.0)
    # moving apart: the start is closest
    assert closest_approach((0, 0), (-1, 0), (3, 0), (5, 0)) == pytest.approx(3.0)
    # crossing paths that meet: (0,0)->(2,2) and (2,0)->(0,2) both at (1,1) at s = 1/2
    assert closest_approach((0, 0), (2, 2), (2, 0), (0, 2)) == 0.0


def test_interaction_terms_by_hand():
    r_next = np.array([[0.0, 0.0], [3.0, 0.0], [10.0, 0.0], [1.0, 0.0]])
    others = np.array([[4.0, 0.0]])
    gap0 = np.array([2.0])
    # gaps: 4-2 = 2, 1-2 < 0, 6-2 = 4 (beyond L_rr = 3), 3-2 = 1
    assert repulsion_term(r_next, others, gap0, 3.0, 1e5).tolist() == [-4.0, 1e5, -9.0, -1.0]
    # the nearest other robot decides
    two = np.array([[4.0, 0.0], [0.0, 2.5]])
    assert repulsion_term(r_next[:1], two, np.array([2.0, 2.0]), 3.0, 1e5).tolist() == [-0.25]
    # attraction: beyond d_0 = 2, (d - 2)^2 summed over the others
    assert attraction_term(r_next, others, 2.0).tolist() == [4.0, 0.0, 16.0, 1.0]
    assert attraction_term(r_next[:1], two, 2.0).tolist() == [4.0 + 0.25]


# --------------------------------------------------------------------- episodes
def test_head_on_swap_collides_where_the_hand_says():
    # b_rep = 0: the robots ignore each other; each steps 3 straight at its goal (E_goal -9,
    # smoothness 0, E_clsn flat at -L^2 since Dist = 4 > L = 3). Centres 30 - 6t apart:
    # they meet at t = 5 (both at x = 20) and part again, so steps 5 and 6 collide.
    w = team_world(
        robot("a", [5, 5], [30, 5], initial_velocity=[3, 0]), robot("b", [35, 5], [10, 5], initial_velocity=[-3, 0])
    )
    team = TeamScene.build(w, team_experiment(repulsion={"weight": 0.0}))
    ep = team_rollout(team, np.array(team_experiment(repulsion={"weight": 0.0}).objective.initial_weights()), 5.0,
                      Experiment().reward)  # fmt: skip
    assert ep.robots[0].positions[:6, 0].tolist() == [5, 8, 11, 14, 17, 20]
    assert ep.pair_collisions == ((0, 1, 5), (0, 1, 6))
    assert ep.min_robot_distance == 0.0
    assert [r.arrival_time for r in ep.robots] == [8, 8]
    assert all(r.min_clearance == 0.0 and r.R_dist == 0.0 for r in ep.robots)  # a robot collision scores R_dist 0
    assert ep.summary()["collision_pairs"] == [{"robots": ["a", "b"], "step": 5}, {"robots": ["a", "b"], "step": 6}]
    # b_rep = 1 is not enough: each plans against where the other *is* (a step 3 ahead keeps a
    # gap of 1 to it), both step, and they meet. b_rep = 2 keeps them 6 apart (and blocked).
    for weight, hits in ((1.0, ((0, 1, 5), (0, 1, 6))), (2.0, ())):
        exp = team_experiment(repulsion={"weight": weight, "L_rr": 5})
        ep = team_rollout(TeamScene.build(w, exp), np.array(exp.objective.initial_weights()), 5.0, exp.reward)
        assert ep.pair_collisions == hits


def test_an_arrived_robot_stays_and_the_episode_ends_when_all_arrive():
    w = team_world(
        robot("a", [5, 5], [11, 5], initial_velocity=[3, 0]), robot("b", [35, 5], [15, 5], initial_velocity=[-3, 0])
    )
    exp = team_experiment(repulsion={"weight": 0.0})
    ep = team_rollout(TeamScene.build(w, exp), np.array(exp.objective.initial_weights()), 5.0, exp.reward)
    a, b = ep.robots
    assert a.arrival_time == 2 and b.arrival_time == 7 and ep.steps == 7 and ep.makespan == 7
    assert len(a.positions) == 3  # a stopped at its goal


def log_joint_policy(team: TeamScene, ep, b: np.ndarray, T: float) -> float:
    """``ln pi`` of the recorded joint trajectory at weights ``b``: the sum over robots and
    steps of ``ln pi_i(v_i(t) | state at t)``, the states replayed from the record."""
    total = 0.0
    R = team.size
    for t in range(ep.steps):
        positions = np.array([rob.positions[min(t, rob.steps)] for rob in ep.robots])
        for i, rob in enumerate(ep.robots):
            if t >= rob.steps:
                continue
            v_prev = rob.velocities[t - 1] if t > 0 else team.robots[i].v0
            E = team.terms(i, positions[i], v_prev, positions)
            e_v = E @ b
            k = int(np.flatnonzero((team.candidates == rob.velocities[t]).all(axis=1))[0])
            z = -(e_v - e_v.min()) / T
            total += z[k] - np.log(np.exp(z).sum())
    assert R == len(ep.robots)
    return total


def central_difference(team, ep, b, T, log_policy=None, h=1e-5) -> list[float]:
    """d ln pi / d b_k of the recorded team episode ``ep`` by a central finite difference, for every k
    (``log_policy``: ln pi of the episode at given weights, default :func:`log_joint_policy`)."""
    logp = log_policy or log_joint_policy
    fd = []
    for k in range(len(b)):
        d = np.zeros(len(b))
        d[k] = h
        fd.append((logp(team, ep, b + d, T) - logp(team, ep, b - d, T)) / (2 * h))
    return fd


def test_team_eligibility_is_the_gradient_of_the_log_joint_policy():
    w = load_world("team_together")
    exp = parse(
        Experiment, {"objective": {"L": 3, "interaction": {"repulsion": {"L_rr": 4}, "attraction": {"d_0": 4}}}}, "e"
    )
    team = TeamScene.build(w, exp)
    b = np.array([1.0, 0.8, 1.2, 0.5, 0.05])
    T = 5.0
    ep = team_rollout(team, b, T, exp.reward, np.random.default_rng(4).random(team.draws))
    assert ep.steps > 10 and np.abs(ep.eligibility[3:]).min() > 1e-3  # the interaction columns matter
    np.testing.assert_allclose(ep.eligibility, central_difference(team, ep, b, T), rtol=1e-5, atol=1e-6)
    # the team's eligibility is the sum of the robots'
    np.testing.assert_allclose(ep.eligibility, sum(r.eligibility for r in ep.robots), rtol=1e-12)


# ------------------------------------------------------------- a team of one
def one_robot_team(world: World) -> World:
    data = world.model_dump(mode="json")
    solo = {k: data.pop(k) for k in ("start", "goal", "initial_velocity", "goal_radius", "robot_radius")}
    return parse(World, {**data, "robots": [{"name": "solo", **solo}]}, "solo.yaml")


@pytest.fixture
def small():
    return parse(World, yaml.safe_load(SMALL), "small")


def test_a_team_of_one_is_the_classic_episode_bit_for_bit(small):
    exp = load_experiment("paper")
    classic, team = Scene.build(small, exp), TeamScene.build(one_robot_team(small), exp)
    b = np.array([1.0, 0.9, 1.1])
    for u in [None, *np.random.default_rng(1).random((20, small.max_steps))]:
        a = rollout(classic, b, 5.0, exp.reward, u)
        t = team_rollout(team, b, 5.0, exp.reward, u)
        solo = t.robots[0]
        for name in ("positions", "velocities", "terms", "energy", "prob", "eligibility"):
            assert np.array_equal(getattr(a, name), getattr(solo, name)), name
        assert (a.R, a.R_time, a.R_dist, a.min_clearance, a.collision_steps) == (
            t.R, t.R_time, t.R_dist, solo.min_clearance, solo.collision_steps)  # fmt: skip
        assert np.array_equal(a.eligibility, t.eligibility)


def test_a_team_of_one_learns_the_classic_weights_bit_for_bit(small):
    exp = load_experiment("paper")
    classic, team = Scene.build(small, exp), TeamScene.build(one_robot_team(small), exp)
    a = run(classic, exp, LearnerState.start(exp), 100, runner=reference_chunk, chunk=40)
    rows = []
    t = run(team, exp, LearnerState.start(exp), 100, runner=reference_chunk, chunk=40,
            on_chunk=lambda batch, s: rows.append(batch.copy()))  # fmt: skip
    assert a.b.tobytes() == t.b.tobytes() and a.rng.random() == t.rng.random()
    assert rows[-1].robot_R[:, 0].tolist() == rows[-1].R.tolist()
