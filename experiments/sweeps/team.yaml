# docs/multi-robot.md, "Results": two robots swapping and crossing with the repulsion
# between robots (experiments/team.yaml), seeds 0, 1, 2, 10^6 episodes each.
# Run:    pathplan sweep experiments/sweeps/team.yaml --out runs/team --workers 2
# Report: pathplan report team runs/team runs/team-together runs/team-control runs/team-safe
name: team
description: Two-robot swap and crossing with the robot-robot repulsion.
worlds: [team_swap, team_crossing]
experiment: team
episodes: 1000000
grid:
  learning.seed: [0, 1, 2]
