"""``pathplan/Plan-v0``: one robot in a world file, one action per step, the paper's reward.

The step is :class:`pathplan_cli.core.episode.Walk`, the one ``plan`` and ``learn``
take, so an agent that samples Eq. (7) over ``info["terms"]`` with ``plan``'s
uniforms reproduces ``plan``'s episode exactly (``tests/test_env_plan.py``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from pathplan_cli import config
from pathplan_cli.config import Experiment, World
from pathplan_cli.core.episode import Walk
from pathplan_cli.core.objective import Scene
from pathplan_cli.core.team import one_robot
from pathplan_cli.errors import PathplanError

REWARDS = ("episode", "dense")
DENSE_SCALE = 10.0
"""Dense reward: full progress start -> goal is worth this much; each colliding step costs as much."""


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
        self.world = world if isinstance(world, World) else config.load_world(world)
        self.experiment = experiment if isinstance(experiment, Experiment) else config.load_experiment(experiment)
        if reward not in REWARDS:
            raise PathplanError(f"reward must be one of {', '.join(REWARDS)}, got {reward!r}")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise PathplanError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.reward_mode = reward
        self.render_mode = render_mode
        one_robot(self.world, self.experiment, "the environment")
        self.scene = Scene.build(self.world, self.experiment)
        self.candidates = self.scene.candidates
        self.d0 = float(np.hypot(*(self.scene.goal - self.scene.start)))
        if self.d0 <= self.scene.goal_radius:
            raise PathplanError(f"{self.world.name}: the start is within goal_radius of the goal; nothing to plan")
        self.action_space = gym.spaces.Discrete(len(self.candidates))
        self.observation_space = self._space()
        self.walk = Walk(self.scene)

    def _space(self) -> gym.spaces.Box:
        s = self.scene
        K, S = len(s.candidates), s.max_steps
        reach = S * float(np.abs(s.candidates).max()) + 1.0  # +1: margin for float32 rounding
        vmax = max(float(np.abs(s.candidates).max()), float(np.abs(s.v0).max())) + 1.0
        dmax = min(s.geometry.width, s.geometry.height) / 2 + 1.0
        lo = np.concatenate([s.start - reach, [-vmax, -vmax], s.goal - s.start - reach, [0.0, 0.0], np.zeros(K)])
        hi = np.concatenate([s.start + reach, [vmax, vmax], s.goal - s.start + reach, [S, dmax], np.full(K, s.L)])
        return gym.spaces.Box(lo.astype(np.float32), hi.astype(np.float32), dtype=np.float32)

    # ------------------------------------------------------------------ API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self.walk = Walk(self.scene)
        E = self.walk.terms()
        return self._obs(E), self._info(E, collided=False)

    def step(self, action):
        w = self.walk
        if w.done:
            raise RuntimeError("the episode has ended; call reset()")
        i = int(action)
        if not 0 <= i < len(self.candidates):
            raise ValueError(f"action {action!r} is outside Discrete({len(self.candidates)})")
        d_before = float(np.hypot(*(self.scene.goal - w.r)))
        collided = w.step(i)
        terminated = w.arrival is not None
        truncated = not terminated and w.done
        reward = 0.0
        if self.reward_mode == "dense":
            progress = d_before - float(np.hypot(*(self.scene.goal - w.r)))
            reward += DENSE_SCALE * (progress / self.d0 - float(collided))
        E = self.walk.terms()
        info = self._info(E, collided)
        if terminated or truncated:
            R, r_time, r_dist = w.reward(self.experiment.reward)
            reward += R
            info.update(arrived=terminated, arrival_time=w.arrival, R=R, R_time=r_time, R_dist=r_dist)
        return self._obs(E), float(reward), terminated, truncated, info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from pathplan_cli.env.render import frame

        return frame(self.world, np.array(self.walk.positions), self.walk.collisions)

    # -------------------------------------------------------------- helpers
    def _obs(self, E: np.ndarray) -> np.ndarray:
        w, s = self.walk, self.scene
        if s.D_clsn > 0:  # E_clsn = -min(Dist, L)^2, or D_clsn > 0 at Dist = 0: invert it, not compute Dist twice
            seen = np.where(E[:, 2] > 0, 0.0, np.sqrt(np.maximum(-E[:, 2], 0.0)))
        else:
            seen = np.minimum(s.geometry.dist(w.r + s.candidates), s.L)
        head = [*w.r, *w.v_prev, *(s.goal - w.r), w.t, w.clearance]
        return np.concatenate([head, seen]).astype(np.float32)

    def _info(self, E: np.ndarray, collided: bool) -> dict[str, Any]:
        w = self.walk
        return {"terms": E, "t": w.t, "collided": collided, "collisions": list(w.collisions), "clearance": w.clearance}
