# Several robots (docs/model.md section 13, docs/multi-robot.md): team_clip.yaml
# with reward.team: goal (a variant, not in the paper): the team's R is 0 after
# any robot-robot contact, else the mean of the robots' c1 A_time + c2 A_dist
# with A_dist on the clearance to obstacles and walls only.
name: team_goal
description: The clipped team experiment (team_clip.yaml) rewarded for the team's goal, every robot arriving with no robot-robot contact.
objective:
  weights: [1.0, 1.0, 1.0]
  D_clsn: 100000
  L: 3
  interaction:
    repulsion: {weight: 1.0, L_rr: 5, D_rr: 100000}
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
