"""The planner of a team as a PettingZoo ``ParallelEnv``: ``parallel_env(world="team_swap", experiment="team")``.

Each robot is an agent, named as in the world; the step is :class:`pathplan_cli.core.team_walk.TeamWalk`
(one :class:`~pathplan_cli.core.episode.Walk` per robot, the others' positions at ``t``, all moving
at once), the state ``team_rollout`` drives, so agents that take the planner's choices over
``info["terms"]`` reproduce its episode exactly (``tests/test_env_team.py``). ``pathplan/Plan-v0``
is this environment for a team of one (:mod:`pathplan_cli.env.plan`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv

from pathplan_cli import config
from pathplan_cli.config import Experiment, World
from pathplan_cli.core.team import TeamScene, combine
from pathplan_cli.core.team_walk import TeamWalk
from pathplan_cli.env import spaces
from pathplan_cli.errors import PathplanError

REWARDS = ("episode", "dense")
DENSE_SCALE = 10.0
"""Dense reward: full progress start -> goal is worth this much; each colliding step costs as much."""


class TeamEnv(ParallelEnv):
    """Robot ``i`` of the world is agent ``world.team[i].name``; ``possible_agents`` in the world's order.

    **Actions** ``Discrete(K)``: the index of a candidate velocity in the planner's order
    (:func:`pathplan_cli.core.candidates.candidate_set`); the velocity is ``env.candidates[a]``.
    **Observation** ``Box(8 + K + 5 (R - 1),)`` float32: :mod:`pathplan_cli.env.spaces`.

    **Reward** ``reward="episode"``: 0 until the agent's last step, then its own part of the team's
    reward, ``R_i = c1 R_time + c2 R_dist`` with its arrival time and its clearance to obstacles,
    walls and the other robots so far (section 13 of ``docs/model.md``). ``reward="dense"`` adds
    each step ``10 (progress to its goal) / |g_i - r_i(0)|`` minus 10 if the step hit an obstacle,
    a wall or a robot. The team's reward (``reward.team``: mean or worst of the robots' final ``R_i``,
    or ``goal``: 0 after a robot-robot contact, else the mean; as the planner computes it) is
    ``info["team"]`` on the episode's last step.

    ``terminated`` on the agent's arrival (it stays put, still seen by the others, and leaves
    ``agents``); ``truncated`` after ``max_steps``. The dynamics are deterministic; ``reset(seed=...)``
    seeds ``self.np_random``, which nothing in the world draws from.
    """

    metadata = {"name": "pathplan_plan_v0", "render_modes": ["rgb_array"], "render_fps": 4, "is_parallelizable": True}

    def __init__(
        self,
        world: str | Path | World = "team_swap",
        experiment: str | Path | Experiment = "team",
        reward: str = "episode",
        render_mode: str | None = None,
    ) -> None:
        self.world = world if isinstance(world, World) else config.load_world(world)
        self.experiment = experiment if isinstance(experiment, Experiment) else config.load_experiment(experiment)
        if reward not in REWARDS:
            raise PathplanError(f"reward must be one of {', '.join(REWARDS)}, got {reward!r}")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise PathplanError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.reward_mode = reward
        self.render_mode = render_mode
        # The agents choose: the experiment's weights and weight field are not the environment's.
        objective = self.experiment.objective.model_copy(update={"weight_field": None})
        self.team = TeamScene.build(self.world, self.experiment.model_copy(update={"objective": objective}))
        self.candidates = self.team.candidates
        self.d0 = [float(np.hypot(*(s.goal - s.start))) for s in self.team.robots]
        for name, s, d in zip(self.team.names, self.team.robots, self.d0, strict=True):
            if d <= s.goal_radius:
                raise PathplanError(
                    f"{self.world.name}: {name}'s start is within goal_radius of its goal; nothing to plan"
                )
        self.possible_agents = list(self.team.names)
        self.action_spaces = {a: gym.spaces.Discrete(len(self.candidates)) for a in self.possible_agents}
        self.observation_spaces = {
            a: spaces.observation_space(self.team, i) for i, a in enumerate(self.possible_agents)
        }
        self.np_random, _ = seeding.np_random()
        self.walk = TeamWalk(self.team)
        self.agents = list(self.possible_agents)

    def observation_space(self, agent: str) -> gym.spaces.Box:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> gym.spaces.Discrete:
        return self.action_spaces[agent]

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None):
        if seed is not None:
            self.np_random, _ = seeding.np_random(seed)
        self.walk = TeamWalk(self.team)
        self.agents = list(self.possible_agents)
        obs, infos = {}, {}
        for i, a in enumerate(self.agents):
            E = self.walk.terms(i)
            obs[a], infos[a] = spaces.observation(self.walk, i, E), self._info(i, E, collided=False)
        return obs, infos

    def step(self, actions: dict[str, Any]):
        tw = self.walk
        if tw.done:
            raise RuntimeError("the episode has ended; call reset()")
        if set(actions) != set(self.agents):
            raise ValueError(f"actions for {sorted(actions)}; the agents acting are {self.agents}")
        index = {a: i for i, a in enumerate(self.possible_agents)}
        chosen = {}
        for a, action in actions.items():
            k = int(action)
            if not 0 <= k < len(self.candidates):
                raise ValueError(f"{a}: action {action!r} is outside Discrete({len(self.candidates)})")
            chosen[index[a]] = k
        before = {i: float(np.hypot(*(tw.team.robots[i].goal - tw.walks[i].r))) for i in chosen}
        contacts = len(tw.pair_collisions)
        hit = tw.step(chosen)
        hit_robot = {i for p in tw.pair_collisions[contacts:] for i in p[:2]}
        obs, rewards, terminated, truncated, infos = {}, {}, {}, {}, {}
        for i in chosen:
            a, w = self.possible_agents[i], tw.walks[i]
            E = tw.terms(i)
            obs[a], infos[a] = spaces.observation(tw, i, E), self._info(i, E, hit[i])
            terminated[a] = w.arrival is not None
            truncated[a] = not terminated[a] and w.done
            reward = 0.0
            if self.reward_mode == "dense":
                progress = before[i] - float(np.hypot(*(tw.team.robots[i].goal - w.r)))
                reward += DENSE_SCALE * (progress / self.d0[i] - float(hit[i] or i in hit_robot))
            if w.done:
                R, r_time, r_dist = tw.reward(i, self.experiment.reward)
                reward += R
                infos[a].update(arrived=terminated[a], arrival_time=w.arrival, R=R, R_time=r_time, R_dist=r_dist)
            rewards[a] = float(reward)
        if tw.done and tw.team.size > 1:
            team = self.team_reward()
            for a in infos:
                infos[a]["team"] = team
        self.agents = [a for a in self.agents if not (terminated[a] or truncated[a])]
        return obs, rewards, terminated, truncated, infos

    def team_reward(self) -> dict[str, Any]:
        """The team's ``R``, ``R_time``, ``R_dist`` from every robot's ``R_i`` so far (``reward.team``: mean,
        worst or goal), each robot's ``R_i`` (``robots``), and the robot-robot collisions ``[name_i, name_j, t]``."""
        parts = [self.walk.reward(i, self.experiment.reward) for i in range(self.team.size)]
        R, r_time, r_dist = combine(parts, self.team.team_reward, self.walk.contact)
        names = self.team.names
        pairs = [[names[i], names[j], t] for i, j, t in self.walk.pair_collisions]
        return {"R": R, "R_time": r_time, "R_dist": r_dist, "robots": [p[0] for p in parts], "collision_pairs": pairs}

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from pathplan_cli.env.render import frame

        return frame(self.world, self.walk)

    def _info(self, i: int, E: np.ndarray, collided: bool) -> dict[str, Any]:
        w = self.walk.walks[i]
        info = {"terms": E, "t": w.t, "collided": collided, "collisions": list(w.collisions)}
        info["clearance"] = self.walk.clearance(i)
        if self.team.size > 1:
            names = self.team.names
            info["robot_collisions"] = [
                [names[j if k == i else k], t] for k, j, t in self.walk.pair_collisions if i in (k, j)
            ]
        return info
