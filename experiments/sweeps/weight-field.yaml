# docs/weight-field.md: global weights against fields of 2x2, 4x4 and 8x8 cells (Sect. 4.3),
# on fig1 and box_and_door, seeds 0, 1, 2, 10^6 episodes each (24 runs).
# Run:    pathplan sweep experiments/sweeps/weight-field.yaml --out runs/weight-field --workers 2
# Report: pathplan report weight-field runs/weight-field
name: weight-field
description: The paper's experiment with global weights and with weight fields of 2x2, 4x4 and 8x8 cells.
worlds: [fig1, box_and_door]
experiment: paper
episodes: 1000000
grid:
  objective.weight_field: [null, {cells: [2, 2]}, {cells: [4, 4]}, {cells: [8, 8]}]
  learning.seed: [0, 1, 2]
