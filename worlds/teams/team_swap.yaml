name: team_swap
description: Two robots swap ends through a corridor 8 wide.
arena: {width: 80, height: 30}
candidates: {v_max: 3, step: 1}
max_steps: 60
obstacles:
  - {type: rectangle, min: [20, 0], max: [60, 10]}
  - {type: rectangle, min: [20, 20], max: [60, 30]}
robots:
  - {name: east, start: [6, 17], goal: [74, 13], initial_velocity: [2, 0], goal_radius: 2, robot_radius: 1}
  - {name: west, start: [74, 17], goal: [6, 13], initial_velocity: [-2, 0], goal_radius: 2, robot_radius: 1}
