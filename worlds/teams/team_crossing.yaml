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
