# docs/multi-robot.md, "The team suite": the paper's planner with the predictive repulsion
# (experiments/team_predict.yaml), its weights tuned by CMA-ES for each world of worlds/team-suite/ alone
# (10^4 episodes each), and at its initial weights ("fixed"), seed 0; 200 held-out episodes per world.
# Run:    pathplan report tuning experiments/sweeps/team-suite-tuning.yaml --out runs/team-suite-tuning
# Report: pathplan report team-study runs/team-suite-orca --tunes runs/team-suite-tuning --index worlds/team-suite/index.csv
name: team-suite-tuning
description: CMA-ES per world of the team suite, with the predictive repulsion.
experiment: team_predict
methods: [cma]
seeds: [0]
cases:
  - {name: team-suite, worlds: ["../../worlds/team-suite/*.yaml"], each: true, budgets: [10000], holdout: 200}
