"""Planners other than the paper's, on the same worlds, metrics and log (docs/multi-robot.md, "ORCA")."""
