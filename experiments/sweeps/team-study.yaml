# docs/multi-robot.md, "The study": the paper's rule and clipped weights on the swap, the crossing
# and the eight-robot circle, seeds 0, 1, 2, 10^5 episodes each (10^6 did not fit the study's time:
# the circle costs about 0.8 ms an episode). The variants: team-study-variants.yaml.
# Run:    pathplan sweep experiments/sweeps/team-study.yaml --out runs/team-study --workers 2
# Report: pathplan report team runs/team-study ...
name: team-study
description: The paper's rule and clipped weights on team_swap, team_crossing and team_circle.
worlds: [team_swap, team_crossing, team_circle]
experiment: team
episodes: 100000
grid:
  learning.clip_weights: [false, true]
  learning.seed: [0, 1, 2]
