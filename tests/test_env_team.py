"""The PettingZoo ``ParallelEnv`` of a team: PettingZoo's API and seed tests, the documented
observation, and the planner step for step (agents taking the planner's choices reproduce
``team_rollout``, deterministic and stochastic)."""

from __future__ import annotations

import dataclasses
import json
import warnings

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test
from pettingzoo.test.seed_test import parallel_seed_test
from typer.testing import CliRunner

from pathplan_cli.cli.app import app
from pathplan_cli.config import World, parse
from pathplan_cli.core.objective import energy
from pathplan_cli.core.policy import argmin, boltzmann_weights, sample
from pathplan_cli.core.team import team_rollout
from pathplan_cli.env import PlanEnv, TeamEnv, parallel_env
from pathplan_cli.errors import PathplanError

CASES = [("team_swap", "team"), ("team_crossing", "team"), ("team_together", "team_together")]


def planner(env: TeamEnv, b: np.ndarray, u: np.ndarray | None):
    """The planner's choice for every agent acting: the argmin of Eq. (1) over ``info["terms"]``
    at weights ``b`` (shared, or row ``i`` for robot ``i``), or its Boltzmann draw with ``u[t R + i]``."""
    T, R = env.experiment.policy.temperature, env.team.size
    rows = np.broadcast_to(b, (R, env.team.n_terms))

    def choose(infos):
        acts = {}
        for a in env.agents:
            i = env.possible_agents.index(a)
            e_v = energy(infos[a]["terms"], rows[i])
            acts[a] = argmin(e_v) if u is None else sample(boltzmann_weights(e_v, T), float(u[infos[a]["t"] * R + i]))
        return acts

    return choose


def play(env: TeamEnv, choose, seed: int = 0):
    """One episode; each agent's summed reward, its last info, and the info of the episode's last step."""
    obs, infos = env.reset(seed=seed)
    total = dict.fromkeys(env.agents, 0.0)
    last = {}
    while env.agents:
        obs, rewards, terminated, truncated, infos = env.step(choose(infos))
        for a in rewards:
            total[a] += rewards[a]
            assert env.observation_space(a).contains(obs[a]), (a, obs[a])
            if terminated[a] or truncated[a]:
                last[a] = infos[a]
    return total, last, infos


def check_same_episode(env: TeamEnv, ep, total, last, final) -> None:
    """Every robot's path, collisions and arrival, each robot's reward and the team's: the rollout's."""
    for i, (a, rob, w) in enumerate(zip(env.possible_agents, ep.robots, env.walk.walks, strict=True)):
        assert np.array(w.positions).tolist() == rob.positions.tolist(), a
        assert tuple(w.collisions) == rob.collision_steps == tuple(last[a]["collisions"])
        assert w.arrival == rob.arrival_time == last[a]["arrival_time"] and last[a]["arrived"] == rob.arrived
        assert total[a] == last[a]["R"] == rob.R  # reward="episode": R_i on the agent's last step, 0 before
        assert env.team_reward()["robots"][i] == rob.R
    assert tuple(env.walk.pair_collisions) == ep.pair_collisions and env.walk.min_distance == ep.min_robot_distance
    team = next(iter(final.values()))["team"]
    assert (team["R"], team["R_time"], team["R_dist"]) == (ep.R, ep.R_time, ep.R_dist)
    names = env.possible_agents
    assert team["collision_pairs"] == [[names[i], names[j], t] for i, j, t in ep.pair_collisions]


@pytest.mark.parametrize("world, experiment", CASES)
def test_the_planners_argmin_in_the_env_is_the_deterministic_team_episode(world, experiment):
    env = parallel_env(world=world, experiment=experiment)
    e = env.experiment
    b = np.array(e.objective.initial_weights())
    ep = team_rollout(env.team, b, e.policy.temperature, e.reward, uniforms=None)
    check_same_episode(env, ep, *play(env, planner(env, b, None)))


def test_the_planners_draws_in_the_env_are_the_stochastic_team_episode():
    """Shared and per-robot weights (a row with ``b3 < 0`` runs into walls), robot ``i`` at step ``t``
    reading ``u[t R + i]``; the seeds together cover what can happen: early and late arrivals,
    timeouts, obstacle and robot-robot collisions."""
    seen = set()
    for world, experiment in CASES:
        env = parallel_env(world=world, experiment=experiment)
        e, team = env.experiment, env.team
        shared = np.array(e.objective.initial_weights())
        rows = np.tile(shared, (team.size, 1))
        rows[-1, 2] = -1.0
        for b in (shared, rows):
            for seed in range(4):
                u = np.random.default_rng(seed).random(team.draws)
                scene = dataclasses.replace(team, per_robot=b.ndim == 2)  # rows: robot i plans with row i
                ep = team_rollout(scene, b, e.policy.temperature, e.reward, uniforms=u)
                check_same_episode(env, ep, *play(env, planner(env, b, u), seed))
                arrivals = {r.arrival_time for r in ep.robots}
                seen |= {"arrival"} if arrivals - {None} else set()
                seen |= {"timeout"} if None in arrivals else set()
                seen |= {"apart"} if len(arrivals - {None}) > 1 else set()
                seen |= {"obstacle"} if any(r.collision_steps for r in ep.robots) else set()
                seen |= {"robots"} if ep.pair_collisions else set()
    assert seen == {"arrival", "timeout", "apart", "obstacle", "robots"}


@pytest.mark.parametrize("world, experiment", [*CASES, ("fig1", "paper")])
def test_pettingzoos_parallel_api_test_passes_without_a_warning(world, experiment):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parallel_api_test(parallel_env(world=world, experiment=experiment), num_cycles=1000)


def test_same_seed_same_episode():
    parallel_seed_test(lambda: parallel_env(world="team_crossing", experiment="team"))
    env = parallel_env(world="team_swap", experiment="team")
    runs = []
    for _ in range(2):
        env.reset(seed=7)
        for a in env.possible_agents:
            env.action_space(a).seed(7)
        play(env, lambda infos: {a: env.action_space(a).sample() for a in env.agents}, seed=7)
        runs.append([np.array(w.positions).tolist() for w in env.walk.walks])
    assert runs[0] == runs[1]


def test_observation_is_the_robots_own_then_the_others():
    env = parallel_env(world="team_swap", experiment="team")
    K = len(env.candidates)
    obs, infos = env.reset(seed=0)
    assert env.possible_agents == ["east", "west"] and obs["east"].shape == (8 + K + 5,)
    east, west = obs["east"], obs["west"]
    # east at (6, 17) after (2, 0), goal (74, 13); west at (74, 17) after (-2, 0)
    assert east[:7].tolist() == [6, 17, 2, 0, 68, -4, 0] and east[8 + K :].tolist() == [68, 0, -2, 0, 0]
    assert west[8 + K :].tolist() == [-68, 0, 2, 0, 0]
    assert infos["east"]["terms"].shape == (K, 4) and infos["east"]["robot_collisions"] == []
    stay = int(np.flatnonzero((env.candidates == 0).all(axis=1))[0])
    right = int(np.flatnonzero((env.candidates == [3, 0]).all(axis=1))[0])
    obs, *_ = env.step({"east": right, "west": stay})
    assert obs["east"][:7].tolist() == [9, 17, 3, 0, 65, -4, 1] and obs["west"][8 + K :].tolist() == [-65, 0, 3, 0, 0]


def test_an_arrived_robot_leaves_the_agents_stays_put_and_is_seen():
    env = parallel_env(world="team_together", experiment="team_together")
    K = len(env.candidates)
    e = env.experiment
    u = np.random.default_rng(4).random(env.team.draws)  # upper arrives at 57, lower at 43
    choose = planner(env, np.array(e.objective.initial_weights()), u)
    obs, infos = env.reset(seed=0)
    while env.agents != ["upper"]:
        obs, rewards, terminated, truncated, infos = env.step(choose(infos))
    assert terminated["lower"] and not truncated["lower"] and infos["lower"]["arrival_time"] == 43
    parked = env.walk.walks[1].r.copy()
    obs, *_ = env.step(choose(infos))
    assert set(obs) == {"upper"} and np.array_equal(env.walk.walks[1].r, parked)
    seen = obs["upper"][8 + K :]
    assert seen[:2].tolist() == (parked - env.walk.walks[0].r).astype(np.float32).tolist() and seen[4] == 1.0


def test_a_team_of_one_is_plan_v0():
    """fig1 through the ParallelEnv and through ``pathplan/Plan-v0``: the same observations, rewards, infos."""
    team, one = parallel_env(world="fig1", experiment="paper"), PlanEnv("fig1")
    assert team.possible_agents == ["robot"] and team.observation_space("robot") == one.observation_space
    b = np.array([1.0, 1.0, 1.0])
    obs, infos = team.reset(seed=0)
    o1, i1 = one.reset(seed=0)
    while team.agents:
        obs, rewards, terminated, truncated, infos = team.step({"robot": argmin(energy(infos["robot"]["terms"], b))})
        o1, r1, te1, tr1, i1 = one.step(argmin(energy(i1["terms"], b)))
        assert np.array_equal(obs["robot"], o1) and (rewards["robot"], terminated["robot"], truncated["robot"]) == (
            r1,
            te1,
            tr1,
        )
        assert infos["robot"].keys() == i1.keys() and np.array_equal(infos["robot"]["terms"], i1["terms"])
    assert i1["collisions"] == [15]  # the unlearned deterministic path of the README


def test_bad_arguments_are_refused_naming_them():
    with pytest.raises(PathplanError, match="reward must be one of"):
        parallel_env(world="team_swap", experiment="team", reward="sparse")
    with pytest.raises(PathplanError, match="parallel_env"):
        PlanEnv("team_swap", "team")
    env = parallel_env(world="team_swap", experiment="team")
    env.reset()
    with pytest.raises(ValueError, match="west"):
        env.step({"east": 0})
    with pytest.raises(ValueError, match="outside Discrete"):
        env.step({"east": 0, "west": len(env.candidates)})


def test_dense_reward_counts_robot_collisions():
    env = parallel_env(world="team_together", experiment="team_together", reward="dense")
    e = env.experiment
    u = np.random.default_rng(3).random(env.team.draws)  # both arrive at 60 after four robot-robot collisions
    total, last, _ = play(env, planner(env, np.array(e.objective.initial_weights()), u))
    for i, a in enumerate(env.possible_agents):
        w, s = env.walk.walks[i], env.team.robots[i]
        progress = 10 * (env.d0[i] - np.hypot(*(s.goal - w.r))) / env.d0[i]
        hits = len({t for p in env.walk.pair_collisions for t in [p[2]] if i in p[:2]} | set(w.collisions))
        assert hits == 4 and total[a] == pytest.approx(last[a]["R"] + progress - 10 * hits)


def test_render_draws_every_robot():
    env = parallel_env(world="team_swap", experiment="team", render_mode="rgb_array")
    env.reset(seed=0)
    before = env.render()
    right, left = (int(np.flatnonzero((env.candidates == v).all(axis=1))[0]) for v in ([3, 0], [-3, 0]))
    for _ in range(3):
        env.step({"east": right, "west": left})
    after = env.render()
    assert before.shape == after.shape == (400, 400, 3) and before.dtype == np.uint8
    assert not np.array_equal(before, after)
    assert parallel_env(world="team_swap", experiment="team").render() is None


def test_boltzmann_agents_in_the_env_reproduce_pathplan_plan():
    """``pathplan plan team_crossing -e team --seed 3``: its uniforms, every robot's trajectory and the team's R."""
    res = CliRunner().invoke(app, ["plan", "team_crossing", "-e", "team", "--seed", "3", "--json"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    env = parallel_env(world="team_crossing", experiment="team")
    u = np.random.default_rng(3).random(env.team.draws)
    total, last, final = play(env, planner(env, np.array(env.experiment.objective.initial_weights()), u))
    for a, robot, w in zip(env.possible_agents, doc["robots"], env.walk.walks, strict=True):
        assert robot["name"] == a and np.array(w.positions).tolist() == robot["trajectory"]
        assert (last[a]["arrival_time"], total[a]) == (robot["arrival_time"], robot["R"])
    assert doc["arrived"] and next(iter(final.values()))["team"]["R"] == doc["R"]


def test_a_parked_robots_paid_reward_is_its_part_so_far_and_info_team_its_final_part():
    """A parks at t = 2 with clearance 2 (the wall y = 0, its disc 1), paid R_A = 0.5 * 10 + 0.5 * 10 * 2/3;
    B then passes 2.5 from A's centre (gap 0.5), so A's final part is 0.5 * 10 + 0.5 * 10 * 0.5/3."""
    world = parse(
        World,
        {
            "arena": {"width": 40, "height": 10},
            "candidates": {"v_max": 3, "step": 1},
            "max_steps": 20,
            "robots": [
                {"name": "A", "start": [5, 3], "goal": [9, 3], "goal_radius": 0.5, "robot_radius": 1},
                {"name": "B", "start": [30, 5.5], "goal": [2, 5.5], "goal_radius": 1, "robot_radius": 1},
            ],
        },
        "park.yaml",
    )
    env = parallel_env(world=world, experiment="team")
    move = {tuple(v): k for k, v in enumerate(env.candidates.tolist())}
    env.reset(seed=0)
    total = {"A": 0.0, "B": 0.0}
    while env.agents:
        acts = {"A": move[(2, 0)], "B": move[(0, 0)] if "A" in env.agents else move[(-3, 0)]}
        obs, rewards, terminated, truncated, infos = env.step({a: acts[a] for a in env.agents})
        for a in rewards:
            total[a] += rewards[a]
    assert env.walk.walks[0].arrival == 2 and env.walk.walks[1].arrival == 11
    assert total["A"] == pytest.approx(5 + 10 / 3) and infos["B"]["team"]["robots"][0] == pytest.approx(5 + 5 / 6)
    assert env.walk.min_distance == pytest.approx(2.5) and not env.walk.pair_collisions
