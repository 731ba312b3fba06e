# Two robots side by side (3 apart, radius 1) meet a disc of radius 2.5 straight
# ahead that would split them, one above and one below.
# Measured under experiments/team_together.yaml (attraction b_att = 0.1, d_0 = 4):
# - unlearned, deterministic: they split around the disc, 11 apart at most
#   (15 without the attraction, 7 at b_att = 0.3; at b_att = 3 they collide
#   with each other), and arrive at t = 24.
# - unlearned, stochastic (T = 5, 2,000 episodes, 3 seeds): success 0.03,
#   robot-robot collision rate 0.89 (nothing keeps them apart).
# - learned (10^6 episodes, experiments/sweeps/team*.yaml, docs/multi-robot.md): every seed the same:
#   all arrive, success 0.35, robot-robot collisions 0.33, b_att 0.1 -> -0.04:
#   the reward has no term for keeping together, and learning turns the
#   attraction slightly into a repulsion. The deterministic path at seed 0's
#   learned b passes the disc 7 apart and grazes it on 2 steps; both arrive at t = 23.
name: team_together
description: Two robots side by side meet a disc straight ahead that would split them.
arena: {width: 80, height: 40}
candidates: {v_max: 3, step: 1}
max_steps: 60
obstacles:
  - {type: circle, center: [40, 20], radius: 2.5}
robots:
  - {name: upper, start: [6, 21.5], goal: [74, 21.5], initial_velocity: [2, 0], goal_radius: 2, robot_radius: 1}
  - {name: lower, start: [6, 18.5], goal: [74, 18.5], initial_velocity: [2, 0], goal_radius: 2, robot_radius: 1}
