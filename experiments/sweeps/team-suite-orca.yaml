# docs/multi-robot.md, "ORCA in a sweep": ORCA on every world of worlds/team-suite/ (56 worlds of
# 2 to 8 robots), evaluation seeds 0, 1, 2, 1,000 perturbed episodes each.
# Needs the optional extra: pip install 'pathplan[baselines]'.
# Run:    pathplan sweep experiments/sweeps/team-suite-orca.yaml --out runs/team-suite-orca --workers 2
# Report: pathplan report team runs/team-suite-orca --eval 1000
name: team-suite-orca
description: ORCA (pyrvo) on the team suite, 3 evaluation seeds.
planner: orca
worlds: ["../../worlds/team-suite/*.yaml"]
experiment: team
episodes: 1000
window: 1000
grid:
  learning.seed: [0, 1, 2]
