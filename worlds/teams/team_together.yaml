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
