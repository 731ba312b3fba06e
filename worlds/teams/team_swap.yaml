# Two robots swap ends through a corridor 10 wide and 40 long (x 20..60, y 10..20).
# Each goal is 4 below the other robot's start.
# Measured under experiments/team.yaml (repulsion b_rep = 1, L_rr = 5):
# - unlearned, deterministic (b = 1, 1, 1, 1): both enter the corridor, stop
#   6 apart in its middle (each plans against where the other is, and the
#   repulsion outweighs the goal), back out to their own ends and time out;
#   no collision, no arrival. Without the repulsion term they meet head on
#   (two robot-robot collisions) and pass through each other.
# - unlearned, stochastic (T = 5, 2,000 episodes, 3 seeds): success 0.05,
#   robot-robot collision rate 0.11 (0.65 without the repulsion term).
# - learned (10^6 episodes, experiments/sweeps/team*.yaml, docs/multi-robot.md): seed 0 learns to pass
#   (success 0.95, robot-robot collisions 0.046, b_rep 1 -> 2.2), seeds 1 and
#   2 drive b3 below 0 and die against the walls (docs/multi-robot.md). The
#   deterministic path at seed 0's learned b deadlocks in the middle, touching.
name: team_swap
description: Two robots swap ends through a corridor 10 wide.
arena: {width: 80, height: 30}
candidates: {v_max: 3, step: 1}
max_steps: 60
obstacles:
  - {type: rectangle, min: [20, 0], max: [60, 10]}
  - {type: rectangle, min: [20, 20], max: [60, 30]}
robots:
  - {name: east, start: [6, 17], goal: [74, 13], initial_velocity: [2, 0], goal_radius: 2, robot_radius: 1}
  - {name: west, start: [74, 17], goal: [6, 13], initial_velocity: [-2, 0], goal_radius: 2, robot_radius: 1}
