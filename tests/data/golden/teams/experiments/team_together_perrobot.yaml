# Several robots (docs/model.md section 13, docs/multi-robot.md): the paper's
# constants, plus an attraction between robots: (d - d_0)^2 beyond d_0.
name: team_together_perrobot
description: The paper's constants with an attraction between the robots (d_0 = 4) instead of a repulsion, for keeping together; clearance scored up to 3 units.
objective:
  weights: [1.0, 1.0, 1.0]
  D_clsn: 100000
  L: 3
  weight_field: {kind: robot}
  interaction:
    attraction: {weight: 0.1, d_0: 4}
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
