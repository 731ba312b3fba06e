# Four robots cross a junction of two corridors 10 wide, each to the opposite
# end, keeping to the right of the centre line (goals 4 off the opposite start).
# Measured under experiments/team.yaml (repulsion b_rep = 1, L_rr = 5):
# - unlearned, deterministic: at the junction every robot turns right into
#   the next corridor (the repulsion and E_goal of the robot ahead) and ends
#   at another robot's start; none arrives, no collision.
# - unlearned, stochastic (T = 5, 2,000 episodes, 3 seeds): success 0.01,
#   robot-robot collision rate 0.30.
# - learned (10^6 episodes, experiments/sweeps/team*.yaml, docs/multi-robot.md): seeds 0 and 2 arrive
#   (all arrive in every episode) by learning b_rep -> 0 and b1 -> 4 to 4.7:
#   robot-robot collision rates 0.27 and 0.56; seed 1 drives b3 below 0 and
#   dies. The deterministic path at seed 0's learned b: all arrive at t = 21,
#   no collision.
name: team_crossing
description: Four robots cross a junction of two corridors 10 wide, each to the opposite end.
arena: {width: 70, height: 70}
candidates: {v_max: 3, step: 1}
max_steps: 60
obstacles:
  - {type: rectangle, min: [0, 0], max: [30, 30]}
  - {type: rectangle, min: [40, 0], max: [70, 30]}
  - {type: rectangle, min: [0, 40], max: [30, 70]}
  - {type: rectangle, min: [40, 40], max: [70, 70]}
robots:
  - {name: east, start: [4, 37], goal: [66, 37], initial_velocity: [2, 0], goal_radius: 2, robot_radius: 1}
  - {name: west, start: [66, 33], goal: [4, 33], initial_velocity: [-2, 0], goal_radius: 2, robot_radius: 1}
  - {name: north, start: [33, 4], goal: [33, 66], initial_velocity: [0, 2], goal_radius: 2, robot_radius: 1}
  - {name: south, start: [37, 66], goal: [37, 4], initial_velocity: [0, -2], goal_radius: 2, robot_radius: 1}
