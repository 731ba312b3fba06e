# docs/multi-robot.md, "ORCA in a sweep": ORCA on every world of worlds/team-suite/ (56 worlds of
# 2 to 8 robots), evaluation seed 0, 20 perturbed episodes each (ORCA takes 0.2-1 s an episode on these
# worlds here: the clearance to their 10-40 obstacles is NumPy's, not the compiled loop's).
# Needs the optional extra: pip install 'pathplan[baselines]'.
# Run:    pathplan sweep experiments/sweeps/team-suite-orca.yaml --out runs/team-suite-orca --workers 2
# Report: pathplan report team-study runs/team-suite-orca --tunes runs/team-suite-tuning --index worlds/team-suite/index.csv
name: team-suite-orca
description: ORCA (pyrvo) on the team suite, one evaluation seed.
planner: orca
worlds: ["../../worlds/team-suite/*.yaml"]
experiment: team
episodes: 20
window: 20
grid:
  learning.seed: [0]
