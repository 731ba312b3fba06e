# Several robots (docs/model.md section 13, docs/multi-robot.md): the paper's
# constants, plus a repulsion between robots shaped like E_clsn.
name: team_safe
description: The team experiment with clearance weighted 3 to 1 over arrival time (c1 = 0.25, c2 = 0.75), so that a collision costs more than a late arrival.
objective:
  weights: [1.0, 1.0, 1.0]
  D_clsn: 100000
  L: 3
  interaction:
    repulsion: {weight: 1.0, L_rr: 5, D_rr: 100000}
policy:
  temperature: 5.0
reward:
  c1: 0.25
  c2: 0.75
  time: {alpha: 0, beta: 0, gamma: 30, delta: 60}
  dist: {alpha: 0, beta: 3, gamma: 2000, delta: 2000}
  team: mean
learning:
  epsilon: 1.0e-5
  episodes: 20000
  seed: 0
