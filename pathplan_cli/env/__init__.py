"""The planner as a Gymnasium environment: ``gymnasium.make("pathplan/Plan-v0", world="fig1")``.

Importing this package registers ``pathplan/Plan-v0`` (:class:`pathplan_cli.env.plan.PlanEnv`);
the observation, actions and rewards are documented there and in ``docs/gym.md``.
"""

from __future__ import annotations

import gymnasium

from pathplan_cli.env.plan import PlanEnv

ENV_ID = "pathplan/Plan-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="pathplan_cli.env.plan:PlanEnv")

__all__ = ["ENV_ID", "PlanEnv"]
