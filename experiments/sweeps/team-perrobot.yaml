# docs/multi-robot.md, "Per-robot weights": each robot of team_swap and team_crossing
# learns its own row of weights (objective.weight_field: {kind: robot}), seeds 0, 1, 2, 10^6 episodes.
# Run:    pathplan sweep experiments/sweeps/team-perrobot.yaml --out runs/team-perrobot --workers 2
# Report: pathplan report team runs/team-perrobot --marker team-perrobot --json docs/team-perrobot.json --figures perrobot
name: team-perrobot
description: Per-robot weights on the swap and the crossing.
worlds: [team_swap, team_crossing]
experiment: team
episodes: 1000000
grid:
  objective.weight_field: [{kind: robot}]
  learning.seed: [0, 1, 2]
