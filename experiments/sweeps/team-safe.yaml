# docs/multi-robot.md, "Results": swap and crossing under experiments/team_safe.yaml
# (c1 = 0.25, c2 = 0.75), seeds 0, 1, 2, 2*10^5 episodes each.
# Run: pathplan sweep experiments/sweeps/team-safe.yaml --out runs/team-safe --workers 2
name: team-safe
description: Swap and crossing with the reward weighted towards safety.
worlds: [team_swap, team_crossing]
experiment: team_safe
episodes: 200000
grid:
  learning.seed: [0, 1, 2]
