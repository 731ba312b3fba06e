# docs/multi-robot.md, "The study": team-tuning-goal.yaml's CMA-ES with every weight searched in
# [0.01, 1000] instead of [0.01, 100] (the tunes of the paper's reward ran into the box's top on the
# circle: b3 = 99.5 and 99.8); seeds 0, 1, 2, 10^5 episodes, 1,000 held-out episodes per world.
# Run and report: pathplan report tuning experiments/sweeps/team-tuning-goal-wide.yaml --out runs/team-tuning-goal-wide
name: team-tuning-goal-wide
description: CMA-ES for the team-goal reward with every weight in [0.01, 1000].
experiment: team_goal
methods: [cma]
seeds: [0, 1, 2]
cases:
  - {name: team_swap, worlds: [team_swap], budgets: [100000], holdout: 1000, box: [0.01, 1000]}
  - {name: team_crossing, worlds: [team_crossing], budgets: [100000], holdout: 1000, box: [0.01, 1000]}
  - {name: team_circle, worlds: [team_circle], budgets: [100000], holdout: 1000, box: [0.01, 1000]}
