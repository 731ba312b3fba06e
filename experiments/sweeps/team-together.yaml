# docs/multi-robot.md, "Results": three robots kept together by the attraction term
# (experiments/team_together.yaml), seeds 0, 1, 2, 10^6 episodes each.
# Run: pathplan sweep experiments/sweeps/team-together.yaml --out runs/team-together --workers 2
name: team-together
description: Three robots with the attraction term.
worlds: [team_together]
experiment: team_together
episodes: 1000000
grid:
  learning.seed: [0, 1, 2]
