# RECONSTRUCTION of the paper's Fig. 1 ("Robot's world in our simulation").
# The figure is lost from the text we have; nothing below is the paper's own
# geometry. What the paper says: a single robot, static obstacles and walls,
# a start and a goal; with b = (1, 1, 1) the deterministic path "ran into an
# obstacle at time 15" and learning fixed that "without delaying arrival".
# First draft: a walled room with a few obstacles, one of them a sharp
# triangle whose corner a straight path can cut (MODEL.md: collisions of the
# deterministic path come from corner cuts). A later issue tunes it.
name: fig1
description: Reconstruction (first draft) of the paper's lost Fig. 1.
arena: {width: 200, height: 200}
start: [20, 20]
goal: [180, 180]
initial_velocity: [0, 0]
goal_radius: 5
robot_radius: 0
candidates: {v_max: 15, step: 1}
max_steps: 100
obstacles:
  - {type: rectangle, min: [60, 40], max: [90, 70]}
  - {type: circle, center: [130, 140], radius: 12}
  - {type: polygon, vertices: [[95, 100], [125, 104], [97, 108]]}
