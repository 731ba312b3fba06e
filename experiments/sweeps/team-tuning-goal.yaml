# docs/multi-robot.md, "The study": the team's weights (b1, b2, b3, b_rep) tuned by CMA-ES and TPE for the
# team-goal reward (experiments/team_goal.yaml: R = 0 after any robot-robot contact), at the learned runs'
# budget (10^5 episodes), on the swap, the crossing and the eight-robot circle, seeds 0, 1, 2; each tune
# scores its weights on 1,000 held-out episodes per world.
# Run and report: pathplan report tuning experiments/sweeps/team-tuning-goal.yaml --out runs/team-tuning-goal
name: team-tuning-goal
description: CMA-ES and TPE for the team-goal reward on the team worlds at the learned runs' budget.
experiment: team_goal
methods: [cma, tpe]
seeds: [0, 1, 2]
cases:
  - {name: team_swap, worlds: [team_swap], budgets: [100000], holdout: 1000}
  - {name: team_crossing, worlds: [team_crossing], budgets: [100000], holdout: 1000}
  - {name: team_circle, worlds: [team_circle], budgets: [100000], holdout: 1000}
