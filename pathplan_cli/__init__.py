"""pathplan: path planning as a discrete optimisation, with REINFORCE-tuned weights.

Implements Igarashi's "Path Planning of a Mobile Robot as a Discrete
Optimization Problem and Adjustment of Weight Parameters in the Objective
Function by Reinforcement Learning" as resolved in ``docs/model.md``.
"""

__version__ = "0.1.0"
