"""Shared fixtures for the test suite.

matplotlib's backend is forced to ``Agg`` before anything can import pyplot,
so plotting tests never need a display. The terminal size a parallel worker is given
(COLUMNS=80, LINES=24) is dropped before the CLI's consoles are made, so a test that
sets COLUMNS for one command gets that width, as in a serial run.
"""

from __future__ import annotations

import os

os.environ["MPLBACKEND"] = "Agg"
os.environ.pop("COLUMNS", None)
os.environ.pop("LINES", None)

from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from pathplan_cli import config  # noqa: E402
from pathplan_cli.config import Experiment, World  # noqa: E402
from pathplan_cli.core.geometry import Geometry  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
WORLDS = sorted((REPO / "worlds").glob("*.yaml"))
EXPERIMENTS = sorted((REPO / "experiments").glob("*.yaml"))


def world_data(**changes: Any) -> dict:
    """A small, valid world document (100 x 100, no obstacles) with ``changes`` applied."""
    data: dict[str, Any] = {
        "name": "tiny",
        "arena": {"width": 100, "height": 100},
        "start": [20, 20],
        "goal": [80, 80],
        "obstacles": [],
    }
    data.update(changes)
    return data


def make_world(**changes: Any) -> World:
    """``world_data(**changes)`` validated as a World."""
    return config.parse(World, world_data(**changes), "test-world.yaml")


def make_geometry(obstacles: list[dict] | None = None, **changes: Any) -> Geometry:
    """Geometry of a 100 x 100 arena with ``obstacles``; start/goal parked at clear corners."""
    changes.setdefault("start", [10, 10])
    changes.setdefault("goal", [90, 90])
    return Geometry.from_world(make_world(obstacles=obstacles or [], **changes))


@pytest.fixture
def paper_experiment() -> Experiment:
    """The paper's constants (the defaults of docs/model.md)."""
    return Experiment()


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)
