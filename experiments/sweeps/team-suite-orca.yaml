# docs/multi-robot.md, "ORCA in a sweep": ORCA on every world of worlds/team-suite/ (56 worlds of
# 2 to 8 robots), evaluation seed 0, 200 perturbed episodes each (the study's size: about 10 min here).
# Needs the optional extra: pip install 'pathplan[baselines]'.
# Run:    pathplan sweep experiments/sweeps/team-suite-orca.yaml --out runs/team-suite-orca --workers 2
# Report: pathplan report team-study runs/team-suite-orca --tunes runs/team-suite-tuning --index worlds/team-suite/index.csv
name: team-suite-orca
description: ORCA (pyrvo) on the team suite, one evaluation seed.
planner: orca
worlds: ["../../worlds/team-suite/*.yaml"]
experiment: team
episodes: 200
window: 200
grid:
  learning.seed: [0]
