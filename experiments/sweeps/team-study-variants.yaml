# docs/multi-robot.md, "The study": the variants, each with clipped weights (experiments/team_clip.yaml):
# the team-goal reward (reward.team: goal), the predictive repulsion (repulsion.predict) and both,
# on the swap, the crossing and the eight-robot circle, seeds 0, 1, 2, 10^5 episodes each.
# Run:    pathplan sweep experiments/sweeps/team-study-variants.yaml --out runs/team-study-variants --workers 2
# Report: pathplan report team-study runs/team-study runs/team-study-variants --tunes runs/team-tuning ...
name: team-study-variants
description: The team-goal reward, the predictive repulsion and both, clipped, on the three team worlds.
worlds: [team_swap, team_crossing, team_circle]
experiment: team_clip
episodes: 100000
grid:
  learning.seed: [0, 1, 2]
zip:
  - reward.team: [goal, mean, goal]
    objective.interaction:
      - {repulsion: {weight: 1.0, L_rr: 5, D_rr: 100000}}
      - {repulsion: {weight: 1.0, L_rr: 5, D_rr: 100000, predict: true}}
      - {repulsion: {weight: 1.0, L_rr: 5, D_rr: 100000, predict: true}}
