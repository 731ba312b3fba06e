"""Procedural worlds in the style of the BARN benchmark, checked solvable on the candidate lattice."""

from pathplan_cli.worldgen.generate import Params, generate
from pathplan_cli.worldgen.lattice import LatticePath, shortest_path
from pathplan_cli.worldgen.metrics import metrics, rank
from pathplan_cli.worldgen.suite import read_index, write

__all__ = ["LatticePath", "Params", "generate", "metrics", "rank", "read_index", "shortest_path", "write"]
