# docs/multi-robot.md, "Clipped weights": swap and crossing under experiments/team_clip.yaml
# (every weight clipped at 0), seeds 0, 1, 2, 10^6 episodes each.
# Run:    pathplan sweep experiments/sweeps/team-clip.yaml --out runs/team-clip --workers 2
# Report: pathplan report team runs/team-clip --marker team-clip --json docs/team-results-clip.json --figures clip
name: team-clip
description: Swap and crossing with every weight clipped at 0 after each update.
worlds: [team_swap, team_crossing]
experiment: team_clip
episodes: 1000000
grid:
  learning.seed: [0, 1, 2]
