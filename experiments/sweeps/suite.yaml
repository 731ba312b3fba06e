# Does the paper's method generalise? Learning on every generated world of
# worlds/suite/ (`pathplan worlds generate`), 3 seeds each; results in docs/suite-results.md
# (`pathplan report suite runs/suite --force` writes it from the sweep).
# Run: pathplan sweep experiments/sweeps/suite.yaml (10^5 episodes per run: 150 runs, about 20 min on 2 cores)
name: suite
description: The paper's experiment on every world of the generated suite, seeds 0, 1, 2.
worlds: ["../../worlds/suite/*.yaml"]
experiment: paper
episodes: 100000
window: 10000
grid:
  learning.seed: [0, 1, 2]
