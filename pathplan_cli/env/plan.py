"""``pathplan/Plan-v0``: one robot in a world file, one action per step, the paper's reward.

A team of one: :class:`pathplan_cli.env.team.TeamEnv`'s step for its one agent, so its step is
:class:`pathplan_cli.core.episode.Walk`, the one ``plan`` and ``learn`` take, and an agent that
samples Eq. (7) over ``info["terms"]`` with ``plan``'s uniforms reproduces ``plan``'s episode
exactly (``tests/test_env_plan.py``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym

from pathplan_cli.config import Experiment, World
from pathplan_cli.core.team import one_robot
from pathplan_cli.env.team import TeamEnv
from pathplan_cli.errors import PathplanError


class PlanEnv(gym.Env):
    """The planner of ``pathplan plan``/``learn`` as a Gymnasium environment.

    **Actions** ``Discrete(K)``: the index of a candidate velocity, in the order of
    :func:`pathplan_cli.core.candidates.candidate_set` (vx ascending, then vy); the
    velocity itself is ``env.unwrapped.candidates[a]``.

    **Observation** ``Box(8 + K,)`` float32 [world units, steps]:

    ====================  =======================================================
    ``[0:2]``             position ``r_t``
    ``[2:4]``             previous velocity ``v_{t-1}`` (``initial_velocity`` at t = 0)
    ``[4:6]``             goal offset ``r_goal - r_t``
    ``[6]``               steps taken ``t``
    ``[7]``               smallest ``Dist`` along the path so far (what ``R_dist`` scores)
    ``[8:8+K]``           ``min(Dist(r_t + v_k), L)`` for every candidate ``k``: what ``E_clsn`` sees
    ====================  =======================================================

    Bounds: a coordinate moves at most ``max |v_k|`` per step, so the position stays within
    ``start +- max_steps * max |v_k|``; the path's ``Dist`` is in ``[0, min(W, H) / 2]``.

    **Reward** ``reward="episode"`` (default): 0 until the last step, then the
    paper's episode reward ``R = c1 R_time + c2 R_dist`` (Sect. 4.1; a timeout
    scores ``R_time = 0``). ``reward="dense"``: each step also earns
    ``10 (|g - r_t| - |g - r_{t+1}|) / |g - r_0|`` (progress, potential-based:
    it sums to 10 on arrival) minus 10 if the step collided.

    ``terminated`` on arrival (``|r_goal - r_t| <= goal_radius``); ``truncated``
    after the world's ``max_steps``. The dynamics are deterministic: ``reset(seed=...)``
    seeds ``self.np_random`` as Gymnasium specifies, and nothing in the world draws from it.

    **info**: ``terms`` (K, 3) float64, the term matrix ``[E_goal, E_smth, E_clsn]`` of
    every candidate at the new state (``E_v = energy(terms, b)``, Eq. 1); ``t``;
    ``collided`` (this step); ``collisions`` (times ``t`` of colliding steps);
    ``clearance`` (as obs[7]). On the last step also ``arrived``, ``arrival_time``,
    ``R``, ``R_time``, ``R_dist``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        world: str | Path | World = "fig1",
        experiment: str | Path | Experiment = "paper",
        reward: str = "episode",
        render_mode: str | None = None,
    ) -> None:
        self.parallel = TeamEnv(world, experiment, reward, render_mode)
        self.world, self.experiment = self.parallel.world, self.parallel.experiment
        try:
            one_robot(self.world, self.experiment, "pathplan/Plan-v0")
        except PathplanError as e:
            raise PathplanError(f"{e}; pathplan_cli.env.parallel_env is the environment of a team") from None
        self.reward_mode, self.render_mode = reward, render_mode
        self.agent = self.parallel.possible_agents[0]
        self.scene = self.parallel.team.robots[0]
        self.candidates = self.parallel.candidates
        self.d0 = self.parallel.d0[0]
        self.action_space = self.parallel.action_space(self.agent)
        self.observation_space = self.parallel.observation_space(self.agent)

    @property
    def walk(self):
        """The robot's :class:`~pathplan_cli.core.episode.Walk`."""
        return self.parallel.walk.walks[0]

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        obs, infos = self.parallel.reset()
        return obs[self.agent], infos[self.agent]

    def step(self, action):
        a = self.agent
        obs, rewards, terminated, truncated, infos = self.parallel.step({a: action})
        return obs[a], rewards[a], terminated[a], truncated[a], infos[a]

    def render(self):
        return self.parallel.render()
