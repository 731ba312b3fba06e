"""``pathplan/Plan-v0``: Gymnasium's checker, the documented spaces, and the step
shared with ``pathplan plan`` (a Boltzmann agent in the env reproduces its episode)."""

from __future__ import annotations

import json
import warnings

import gymnasium
import numpy as np
import pytest
from conftest import make_world
from gymnasium.utils.env_checker import check_env
from typer.testing import CliRunner

from pathplan_cli import config
from pathplan_cli.cli.app import app
from pathplan_cli.core.objective import energy
from pathplan_cli.core.policy import boltzmann_weights, sample
from pathplan_cli.env import ENV_ID, PlanEnv
from pathplan_cli.errors import PathplanError

SMALL = dict(
    arena={"width": 40, "height": 30},
    start=[5, 5],
    goal=[33, 24],
    goal_radius=1.5,
    candidates={"v_max": 3, "step": 1},
    max_steps=25,
    obstacles=[{"type": "rectangle", "min": [15, 10], "max": [22, 18]}],
)


def small_env(**kw) -> PlanEnv:
    return PlanEnv(make_world(**SMALL), **kw)


@pytest.mark.parametrize("world", ["fig1", make_world(**SMALL)])
def test_gymnasium_env_checker_passes_without_a_warning(world):
    env = gymnasium.make(ENV_ID, world=world, render_mode="rgb_array").unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env, skip_render_check=False)


def test_make_by_id_with_a_bundled_name_or_a_path(tmp_path):
    env = gymnasium.make(ENV_ID, world="fig1")
    assert isinstance(env.unwrapped, PlanEnv)
    K = len(env.unwrapped.candidates)
    assert env.action_space == gymnasium.spaces.Discrete(K)
    assert env.observation_space.shape == (8 + K,)
    path = tmp_path / "small.yaml"
    path.write_text(config.dump(make_world(**SMALL)))
    assert gymnasium.make(ENV_ID, world=str(path)).unwrapped.world.name == "tiny"
    with pytest.raises(PathplanError):
        PlanEnv("no-such-world")
    with pytest.raises(PathplanError):
        PlanEnv("fig1", reward="sparse")


def test_observation_fields_are_the_documented_ones():
    env = small_env()
    obs, info = env.reset(seed=0)
    s = env.scene
    assert obs[0:2].tolist() == [5, 5] and obs[2:4].tolist() == list(s.v0) and obs[4:6].tolist() == [28, 19]
    assert obs[6] == 0 and obs[7] == pytest.approx(5.0)  # 5 from the walls x = 0 and y = 0
    seen = np.minimum(s.geometry.dist(s.start + s.candidates), s.L)
    assert np.allclose(obs[8:], seen) and seen.min() < s.L  # some candidates see the walls
    assert info["terms"].shape == (len(s.candidates), 3)
    assert np.array_equal(info["terms"], s.terms(s.start, s.v0))
    a = int(np.flatnonzero((s.candidates == [2, 1]).all(axis=1))[0])
    obs, reward, terminated, truncated, info = env.step(a)
    assert obs[0:2].tolist() == [7, 6] and obs[2:4].tolist() == [2, 1] and obs[6] == 1
    assert (reward, terminated, truncated, info["collided"]) == (0.0, False, False, False)


def run_episode(env, choose):
    obs, info = env.reset(seed=1)
    total, steps = 0.0, 0
    while True:
        obs, reward, terminated, truncated, info = env.step(choose(info, steps))
        total += reward
        steps += 1
        if terminated or truncated:
            return total, steps, terminated, truncated, info


def test_truncated_at_max_steps_with_the_papers_reward():
    env = small_env()
    zero = int(np.flatnonzero((env.candidates == 0).all(axis=1))[0])
    total, steps, terminated, truncated, info = run_episode(env, lambda info, t: zero)
    assert (steps, terminated, truncated, info["arrived"]) == (25, False, True, False)
    assert info["R_time"] == 0.0 and total == info["R"]  # a timeout scores R_time = 0
    with pytest.raises(RuntimeError):
        env.step(zero)


def test_dense_reward_is_progress_minus_collisions_plus_R():
    b = np.array([1.0, 0.0, 0.0])  # straight at the goal, through the box
    greedy = lambda info, t: int(np.argmin(energy(info["terms"], b)))  # noqa: E731
    sparse = run_episode(small_env(), greedy)
    env = small_env(reward="dense")
    total, _, terminated, _, info = run_episode(env, greedy)
    assert terminated and info["collisions"] and info["R"] == sparse[0]
    d0 = np.hypot(28, 19)
    progress = 10 * (d0 - np.hypot(*(env.scene.goal - env.walk.r))) / d0
    assert total == pytest.approx(info["R"] + progress - 10 * len(info["collisions"]))


def test_render_draws_the_path_so_far():
    env = small_env(render_mode="rgb_array")
    env.reset(seed=0)
    before = env.render()
    for _ in range(5):
        env.step(int(np.argmin(env.walk.terms()[:, 0])))
    after = env.render()
    assert before.shape == after.shape == (400, 400, 3) and before.dtype == np.uint8
    assert not np.array_equal(before, after)
    assert small_env().render() is None


@pytest.mark.parametrize("seed", [0, 3])
def test_a_boltzmann_agent_in_the_env_reproduces_plan(seed):
    """The same uniforms as ``plan`` (``default_rng(seed).random(max_steps)``), Eq. (7) over ``info["terms"]``."""
    res = CliRunner().invoke(app, ["plan", "fig1", "--seed", str(seed), "--json"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    env = gymnasium.make(ENV_ID, world="fig1")
    T = env.unwrapped.experiment.policy.temperature
    b = np.array(env.unwrapped.experiment.objective.weights)
    u = np.random.default_rng(seed).random(env.unwrapped.scene.max_steps)
    total, steps, terminated, truncated, info = run_episode(
        env, lambda info, t: sample(boltzmann_weights(energy(info["terms"], b), T), float(u[t]))
    )
    assert np.array(env.unwrapped.walk.positions).tolist() == doc["trajectory"]
    assert info["collisions"] == doc["collision_steps"] and terminated == doc["arrived"]
    assert (total, info["R"], info["R_time"], info["R_dist"]) == (doc["R"], doc["R"], doc["R_time"], doc["R_dist"])
    assert info["clearance"] == doc["min_clearance"] and steps == doc["steps"]
