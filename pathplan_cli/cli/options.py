"""Options used by several commands, as ``Annotated`` aliases, and turning them into config."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from pathplan_cli import config

DEFAULT_WORLD = "worlds/fig1.yaml"
DEFAULT_EXPERIMENT = "experiments/paper.yaml"

WorldArg = Annotated[
    str, typer.Argument(help="World YAML (a path, or the name of a bundled world).", show_default=True)
]
ExperimentOpt = Annotated[str, typer.Option("--experiment", "-e", help="Experiment YAML (a path, or a bundled name).")]
WeightsOpt = Annotated[str | None, typer.Option("--weights", "-w", help="b1,b2,b3 (overrides the experiment).")]
WeightFieldOpt = Annotated[
    str | None,
    typer.Option("--weight-field", help="NX,NY: weights per cell of an NX x NY grid over the arena (Sect. 4.3)."),
]
# Numbers are checked by Click before a command runs (exit 2, "Invalid value for '--flag'"),
# so a bad value never leaves a half-made run directory behind.
SeedOpt = Annotated[int | None, typer.Option("--seed", min=0, help="Random seed (overrides the experiment).")]


def _positive(value: float | None) -> float | None:
    if value is not None and not value > 0:  # also refuses nan
        raise typer.BadParameter(f"{value:g} is not in the range x>0.")
    return value


TemperatureOpt = Annotated[
    float | None,
    typer.Option(
        "--temperature", "-T", callback=_positive, help="Boltzmann temperature T > 0 (overrides the experiment)."
    ),
]
EpisodesOpt = Annotated[
    int | None, typer.Option("--episodes", "-n", min=1, help="Episodes in all (overrides the experiment).")
]
BatchOpt = Annotated[
    int | None,
    typer.Option("--batch", "-B", min=1, help="Variant: B episodes at frozen b per update (1 = the paper)."),
]
PathEveryOpt = Annotated[
    int,
    typer.Option("--path-every", min=0, help="Log every Nth path as a Foxglove SceneUpdate (0 = no paths)."),
]
CheckpointEveryOpt = Annotated[int, typer.Option("--checkpoint-every", min=1, help="Episodes between checkpoints.")]
WindowOpt = Annotated[int, typer.Option("--window", min=1, help="Episodes per averaging window.")]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print one JSON object on stdout instead of tables.")]
RunArg = Annotated[Path, typer.Argument(help="A run directory made by `pathplan learn`.")]


def load(world: str, experiment: str, **overrides: Any) -> tuple[config.World, config.Experiment]:
    """The world and the experiment with the flags given (``None`` keeps the file's value)."""
    w = config.load_world(world)
    e = config.load_experiment(experiment)
    if overrides.get("weights") is not None:
        overrides["weights"] = config.parse_weights(overrides["weights"])
    if overrides.get("weight_field") is not None:
        overrides["weight_field"] = config.parse_cells(overrides["weight_field"])
    e = config.with_overrides(e, **overrides)
    config.check_together(w, e, config.resolve("worlds", world), config.resolve("experiments", experiment))
    return w, e
