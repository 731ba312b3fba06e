"""Configuration: YAML -> frozen, validated ``World`` and ``Experiment`` objects.

``models`` defines the world and the field types, ``experiment`` the
experiment (fields, units, checks), ``messages`` turns pydantic's
errors into messages naming file and field, ``load`` reads files and bundled
worlds, ``overrides`` lays command-line values over an experiment. Callers
import from here.
"""

from pathplan_cli.config.experiment import Achievement, Experiment, Learning, Objective, Policy, Reward
from pathplan_cli.config.load import (
    bundled,
    check_together,
    dump,
    load_experiment,
    load_world,
    parse,
    read_yaml,
    resolve,
)
from pathplan_cli.config.models import (
    Arena,
    CandidateSet,
    Circle,
    Obstacle,
    Polygon,
    Rectangle,
    World,
    clearance,
    obstacle_outlines,
)
from pathplan_cli.config.overrides import parse_cells, parse_weights, with_overrides
from pathplan_cli.config.sweep import load_sweep as load_sweep

__all__ = [
    "Achievement",
    "Arena",
    "CandidateSet",
    "Circle",
    "Experiment",
    "Learning",
    "Objective",
    "Obstacle",
    "Policy",
    "Polygon",
    "Rectangle",
    "Reward",
    "World",
    "bundled",
    "check_together",
    "clearance",
    "dump",
    "load_experiment",
    "load_world",
    "obstacle_outlines",
    "parse",
    "parse_cells",
    "parse_weights",
    "read_yaml",
    "resolve",
    "with_overrides",
]
