# docs/multi-robot.md, "The study": with the predictive repulsion (experiments/team_predict.yaml), every weight of the team (b1, b2, b3, b_rep) tuned by CMA-ES and TPE
# at the learned runs' budget (10^5 episodes), on the swap, the crossing and the eight-robot circle, seeds 0, 1, 2;
# each tune scores its weights on 1,000 held-out episodes per world.
# Run and report: pathplan report tuning experiments/sweeps/team-tuning-predict.yaml --out runs/team-tuning-predict
name: team-tuning-predict
description: CMA-ES and TPE with the predictive repulsion on the team worlds at the learned runs' budget.
experiment: team_predict
methods: [cma, tpe]
seeds: [0, 1, 2]
cases:
  - {name: team_swap, worlds: [team_swap], budgets: [100000], holdout: 1000}
  - {name: team_crossing, worlds: [team_crossing], budgets: [100000], holdout: 1000}
  - {name: team_circle, worlds: [team_circle], budgets: [100000], holdout: 1000}
