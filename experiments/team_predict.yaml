# Several robots (docs/model.md section 13, docs/multi-robot.md): the paper's
# constants, plus a repulsion between robots shaped like E_clsn; team_clip.yaml with
# repulsion.predict: true: the gap is taken against where each other robot will be if it
# keeps its last velocity (a variant, not in the paper).
name: team_predict
description: team_clip.yaml with the predictive repulsion (the closest approach during the step against each other robot's step at its last velocity).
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
  team: mean
learning:
  epsilon: 1.0e-5
  episodes: 20000
  seed: 0
  clip_weights: true
