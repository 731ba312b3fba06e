# RECONSTRUCTION of the paper's Fig. 1 ("Robot's world in our simulation").
# The figure is lost from the text we have; nothing below is the paper's own
# geometry. What the paper says: a single robot, static obstacles and walls,
# a start and a goal; with b = (1, 1, 1) the deterministic path "ran into an
# obstacle at time 15"; learning raised the mean reward from 4.35 to 8.17,
# mostly through R_dist, with b3 growing; the learned path did not collide
# and arrived no later.
# INTERIM choice from scripts/search_world.py (issue 5; see docs/world-search.md):
# a walled 250 x 250 room, a disc and a box that narrow the diagonal; the
# deterministic robot cuts the box's corner at time 15.
name: fig1
description: Reconstruction (interim) of the paper's lost Fig. 1 - a room with a disc and a box.
arena: {width: 250, height: 250}
start: [20, 20]
goal: [230, 230]
initial_velocity: [-3, 12]
goal_radius: 1.7
robot_radius: 0
candidates: {v_max: 15, step: 1}
max_steps: 100
obstacles:
  - {type: rectangle, min: [159, 136], max: [212, 182]}
  - {type: circle, center: [99, 152], radius: 18}
