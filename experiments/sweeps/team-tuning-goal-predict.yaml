# docs/multi-robot.md, "The study": both variants (experiments/team_goal_predict.yaml: the team-goal reward
# and the predictive repulsion), the team's weights tuned by CMA-ES at the learned runs' budget (10^5
# episodes) on the swap, the crossing and the eight-robot circle, seeds 0, 1, 2; 1,000 held-out episodes.
# Run and report: pathplan report tuning experiments/sweeps/team-tuning-goal-predict.yaml --out runs/team-tuning-goal-predict
name: team-tuning-goal-predict
description: CMA-ES for the team-goal reward with the predictive repulsion on the team worlds.
experiment: team_goal_predict
methods: [cma]
seeds: [0, 1, 2]
cases:
  - {name: team_swap, worlds: [team_swap], budgets: [100000], holdout: 1000}
  - {name: team_crossing, worlds: [team_crossing], budgets: [100000], holdout: 1000}
  - {name: team_circle, worlds: [team_circle], budgets: [100000], holdout: 1000}
