"""The planner as environments: ``gymnasium.make("pathplan/Plan-v0", world="fig1")`` for one robot,
``parallel_env(world="team_swap", experiment="team")`` (PettingZoo) for a team.

Importing this package registers ``pathplan/Plan-v0`` (:class:`pathplan_cli.env.plan.PlanEnv`,
a team of one of :class:`pathplan_cli.env.team.TeamEnv`); observations, actions and rewards
are documented there and in ``docs/gym.md``.
"""

from __future__ import annotations

import gymnasium

from pathplan_cli.env.plan import PlanEnv
from pathplan_cli.env.team import TeamEnv

ENV_ID = "pathplan/Plan-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="pathplan_cli.env.plan:PlanEnv")


def parallel_env(**kwargs) -> TeamEnv:
    """PettingZoo's constructor name: ``parallel_env(world=..., experiment=..., reward=..., render_mode=...)``."""
    return TeamEnv(**kwargs)


__all__ = ["ENV_ID", "PlanEnv", "TeamEnv", "parallel_env"]
