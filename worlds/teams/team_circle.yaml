# Eight robots on a circle of radius 24 around a disc of radius 6, each going to
# the antipodal point: every goal is the start of the robot opposite (the
# antipodal circle of multi-robot benchmarks). Starts on the half-unit lattice,
# so the compiled team loop plans it.
# Measured under experiments/team.yaml (repulsion b_rep = 1, L_rr = 5), unlearned
# (b = 1, 1, 1, 1):
# - deterministic (`pathplan plan team_circle -e team --deterministic`): all
#   eight head for the centre and stop around the disc by t = 10 (east, north at
#   10 from its centre, the diagonal four at 7.1, touching it with clearance
#   0.07); west and south then back out to their own ends. None arrives, no
#   collision, the closest two robots 5.83 apart.
# - stochastic (`pathplan evaluate team_circle -e team`: 10,000 episodes, T = 5,
#   seed 0): success 0.0001 (one episode), robot-robot collision rate 0.21,
#   robot-obstacle collision rate 0.50, a robot arrives in 0.25 of its
#   episodes, the closest two robots 3.05 apart on average, R 1.72.
name: team_circle
description: Eight robots on a circle, each to the antipodal point, around a central disc.
arena: {width: 60, height: 60}
candidates: {v_max: 3, step: 1}
max_steps: 60
obstacles:
  - {type: circle, center: [30, 30], radius: 6}
robots:
  - {name: east, start: [54, 30], goal: [6, 30], initial_velocity: [-2, 0], goal_radius: 2, robot_radius: 1}
  - {name: northeast, start: [47, 47], goal: [13, 13], initial_velocity: [-1.5, -1.5], goal_radius: 2, robot_radius: 1}
  - {name: north, start: [30, 54], goal: [30, 6], initial_velocity: [0, -2], goal_radius: 2, robot_radius: 1}
  - {name: northwest, start: [13, 47], goal: [47, 13], initial_velocity: [1.5, -1.5], goal_radius: 2, robot_radius: 1}
  - {name: west, start: [6, 30], goal: [54, 30], initial_velocity: [2, 0], goal_radius: 2, robot_radius: 1}
  - {name: southwest, start: [13, 13], goal: [47, 47], initial_velocity: [1.5, 1.5], goal_radius: 2, robot_radius: 1}
  - {name: south, start: [30, 6], goal: [30, 54], initial_velocity: [0, 2], goal_radius: 2, robot_radius: 1}
  - {name: southeast, start: [47, 13], goal: [13, 47], initial_velocity: [-1.5, 1.5], goal_radius: 2, robot_radius: 1}
