# docs/multi-robot.md, "ORCA in a sweep": ORCA on the swap, the crossing and the circle, evaluation
# seeds 0, 1, 2, 2,000 perturbed episodes each, scored by the same code as the paper's planner.
# Needs the optional extra: pip install 'pathplan[baselines]'.
# Run:    pathplan sweep experiments/sweeps/team-orca.yaml --out runs/team-orca --workers 2
# Report: pathplan report team runs/team-orca runs/team-clip --eval 2000   (ORCA beside the learned runs)
name: team-orca
description: ORCA (pyrvo) on team_swap, team_crossing and team_circle, 3 evaluation seeds.
planner: orca
worlds: [team_swap, team_crossing, team_circle]
experiment: team
episodes: 2000
window: 2000
grid:
  learning.seed: [0, 1, 2]
