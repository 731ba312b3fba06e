# docs/multi-robot.md, "Results": the control, team_swap under experiments/team.yaml
# without any term between robots, seeds 0, 1, 2, 10^6 episodes each.
# Run: pathplan sweep experiments/sweeps/team-control.yaml --out runs/team-control --workers 2
name: team-control
description: team_swap without the repulsion between robots (the control).
worlds: [team_swap]
experiment: team
episodes: 1000000
grid:
  objective.interaction: [null]
  learning.seed: [0, 1, 2]
