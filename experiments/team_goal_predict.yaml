# Several robots (docs/model.md section 13, docs/multi-robot.md): team_goal.yaml
# with repulsion.predict (both variants, not in the paper): the team-goal reward and the
# repulsion against the others' steps predicted from their last velocities.
name: team_goal_predict
description: The team-goal experiment (team_goal.yaml) with the predictive repulsion (repulsion.predict).
objective:
  weights: [1.0, 1.0, 1.0]
  D_clsn: 100000
  L: 3
  interaction:
    repulsion: {weight: 1.0, L_rr: 5, D_rr: 100000, predict: true}
policy:
  temperature: 5.0
reward:
  c1: 0.5
  c2: 0.5
  time: {alpha: 0, beta: 0, gamma: 30, delta: 60}
  dist: {alpha: 0, beta: 3, gamma: 2000, delta: 2000}
  team: goal
learning:
  epsilon: 1.0e-5
  episodes: 20000
  seed: 0
  clip_weights: true
