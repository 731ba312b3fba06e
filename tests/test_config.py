"""Loading worlds and experiments: every bad document raises a PathplanError
that names the file and the field; every bundled file loads; dump round-trips."""

from __future__ import annotations

import math
import re

import pytest
import yaml
from conftest import EXPERIMENTS, WORLDS, world_data

from pathplan_cli import config
from pathplan_cli.config import Circle, Experiment, Polygon, Rectangle, World
from pathplan_cli.errors import PathplanError


def _drop(d: dict, key: str) -> dict:
    return {k: v for k, v in d.items() if k != key}


# (case id, document, field the message must name, extra text the message must contain)
BAD_WORLDS = [
    ("missing field", _drop(world_data(), "goal"), "goal", "required"),
    ("missing nested field", world_data(arena={"width": 100}), "arena.height", "required"),
    ("wrong type", world_data(arena={"width": "wide", "height": 100}), "arena.width", "number"),
    ("wrong shape", world_data(start=[1, 2, 3]), "start", "2 items"),
    ("wrong int", world_data(max_steps=10.5), "max_steps", "integer"),
    ("not finite", world_data(goal=[float("nan"), 3]), "goal[0]", "finite"),
    (
        "negative radius",
        world_data(obstacles=[{"type": "circle", "center": [50, 50], "radius": -1}]),
        "obstacles[0].radius",
        "greater than 0",
    ),
    ("negative goal radius", world_data(goal_radius=-2), "goal_radius", "greater than or equal to 0"),
    (
        "start inside obstacle",
        world_data(obstacles=[{"type": "rectangle", "min": [10, 10], "max": [30, 30]}]),
        "start",
        "inside an obstacle",
    ),
    (
        "goal inside obstacle",
        world_data(obstacles=[{"type": "circle", "center": [80, 80], "radius": 3}]),
        "goal",
        "inside an obstacle",
    ),
    ("goal on a wall", world_data(goal=[100, 80]), "goal", "on a wall"),
    ("start outside arena", world_data(start=[-5, 20]), "start", "outside the arena"),
    ("unknown key", world_data(stat=[1, 2]), "stat", "did you mean `start`"),
    ("unknown nested key", world_data(candidates={"v_mx": 3}), "candidates.v_mx", "did you mean `v_max`"),
    (
        "unknown key in obstacle",
        world_data(obstacles=[{"type": "circle", "center": [50, 50], "raduis": 3}]),
        "obstacles[0].raduis",
        "did you mean `radius`",
    ),
    (
        "unknown obstacle type",
        world_data(obstacles=[{"type": "square", "center": [50, 50]}]),
        "obstacles[0].type",
        "rectangle",
    ),
    ("obstacle without type", world_data(obstacles=[{"center": [50, 50]}]), "obstacles[0]", "type"),
    (
        "inverted rectangle",
        world_data(obstacles=[{"type": "rectangle", "min": [60, 60], "max": [40, 40]}]),
        "obstacles[0]",
        "min",
    ),
    (
        "non-simple polygon",
        world_data(obstacles=[{"type": "polygon", "vertices": [[40, 40], [60, 60], [60, 40], [40, 50]]}]),
        "obstacles[0]",
        "not simple",
    ),
    (
        "symmetric bow-tie polygon",  # signed area 0, but the defect is the crossing
        world_data(obstacles=[{"type": "polygon", "vertices": [[40, 40], [60, 60], [60, 40], [40, 60]]}]),
        "obstacles[0]",
        "not simple",
    ),
    (
        "collinear polygon",
        world_data(obstacles=[{"type": "polygon", "vertices": [[40, 40], [50, 50], [60, 60]]}]),
        "obstacles[0]",
        "zero area",
    ),
    (
        "polygon with two vertices",
        world_data(obstacles=[{"type": "polygon", "vertices": [[40, 40], [60, 60]]}]),
        "obstacles[0].vertices",
        "at least 3",
    ),
]


def _check_message(err: PathplanError, source: str, field: str, extra: str) -> None:
    msg = str(err)
    assert msg.startswith(source), msg
    assert f"`{field}" in msg, msg
    assert extra in msg, msg


@pytest.mark.parametrize("case, data, field, extra", BAD_WORLDS, ids=[c[0] for c in BAD_WORLDS])
def test_bad_world_document(case, data, field, extra):
    with pytest.raises(PathplanError) as info:
        config.parse(World, data, "x.yaml")
    _check_message(info.value, "x.yaml", field, extra)


@pytest.mark.parametrize("case, data, field, extra", BAD_WORLDS, ids=[c[0] for c in BAD_WORLDS])
def test_bad_world_file(case, data, field, extra, tmp_path):
    path = tmp_path / "bad_world.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    with pytest.raises(PathplanError) as info:
        config.load_world(path)
    _check_message(info.value, str(path), field, extra)


BAD_EXPERIMENTS = [
    ("unknown nested key", {"objective": {"wieghts": [1, 1, 1]}}, "objective.wieghts", "did you mean `weights`"),
    ("unknown top key", {"polcy": {}}, "polcy", "did you mean `policy`"),
    (
        "unknown deep key",
        {"reward": {"time": {"alpa": 0, "beta": 0, "gamma": 20, "delta": 50}}},
        "reward.time.alpa",
        "did you mean `alpha`",
    ),
    ("too few weights", {"objective": {"weights": [1, 1]}}, "objective.weights", "missing"),
    ("wrong type", {"objective": {"weights": [1, "x", 1]}}, "objective.weights[1]", "number"),
    ("negative temperature", {"policy": {"temperature": -1}}, "policy.temperature", "greater than 0"),
    ("zero L", {"objective": {"L": 0}}, "objective.L", "greater than 0"),
    (
        "unordered trapezoid",
        {"reward": {"time": {"alpha": 5, "beta": 0, "gamma": 20, "delta": 50}}},
        "reward.time",
        "alpha",
    ),
    ("zero episodes", {"learning": {"episodes": 0}}, "learning.episodes", "greater than 0"),
    ("negative c1", {"reward": {"c1": -0.5}}, "reward.c1", "greater than or equal to 0"),
]


@pytest.mark.parametrize("case, data, field, extra", BAD_EXPERIMENTS, ids=[c[0] for c in BAD_EXPERIMENTS])
def test_bad_experiment_document(case, data, field, extra, tmp_path):
    with pytest.raises(PathplanError) as info:
        config.parse(Experiment, data, "x.yaml")
    _check_message(info.value, "x.yaml", field, extra)
    path = tmp_path / "bad_experiment.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    with pytest.raises(PathplanError) as info:
        config.load_experiment(path)
    _check_message(info.value, str(path), field, extra)


# ------------------------------------------------------------ not a document
@pytest.mark.parametrize(
    "text, expected",
    [
        ("arena: [1, 2\nstart: x\n", r"not valid YAML at line \d+, column \d+"),
        ("a: b: c\n", r"not valid YAML at line 1"),
        ("\tarena: 1\n", r"not valid YAML"),
        ("- 1\n- 2\n", r"expected a mapping .* got list"),
        ("just some words\n", r"expected a mapping .* got str"),
        ("", r"`arena`: required field is missing"),  # an empty file is an empty mapping
        ("# only a comment\n", r"`start`: required field is missing"),
    ],
    ids=["unclosed list", "nested colon", "tab", "list", "scalar", "empty", "comment only"],
)
def test_world_file_that_is_not_a_world(text, expected, tmp_path):
    path = tmp_path / "w.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(PathplanError) as info:
        config.load_world(path)
    msg = str(info.value)
    assert msg.startswith(str(path)), msg
    assert re.search(expected, msg), msg


def test_binary_file_and_missing_file(tmp_path):
    path = tmp_path / "w.yaml"
    path.write_bytes(b"\xff\xfe\x00\x81garbage")
    with pytest.raises(PathplanError, match=re.escape(str(path))):
        config.load_world(path)
    with pytest.raises(PathplanError, match="no such file"):
        config.load_world(tmp_path / "nowhere.yaml")
    with pytest.raises(PathplanError, match="bundled"):
        config.load_experiment("no_such_experiment")


def test_parse_of_non_mapping_names_the_source():
    for data in ([1, 2], "text", 5):
        with pytest.raises(PathplanError, match=r"^src\.yaml: expected a mapping"):
            config.parse(World, data, "src.yaml")


def test_empty_experiment_is_all_defaults(tmp_path):
    path = tmp_path / "e.yaml"
    path.write_text("", encoding="utf-8")
    assert config.load_experiment(path) == Experiment()


# ---------------------------------------------------------------- good files
@pytest.mark.parametrize("path", WORLDS, ids=[p.stem for p in WORLDS])
def test_bundled_worlds_load(path):
    world = config.load_world(path)
    assert isinstance(world, World)
    assert config.load_world(path.stem) == world  # by bundled name, too


@pytest.mark.parametrize("path", EXPERIMENTS, ids=[p.stem for p in EXPERIMENTS])
def test_bundled_experiments_load(path):
    exp = config.load_experiment(path)
    assert isinstance(exp, Experiment)
    assert config.load_experiment(path.stem) == exp


def test_bundled_files_exist_and_paper_experiment_is_the_model():
    assert {p.stem for p in WORLDS} >= {"fig1"}
    assert {p.stem for p in EXPERIMENTS} >= {"paper"}
    assert set(config.bundled("worlds")) >= {p.stem for p in WORLDS}
    # the paper's experiment file states exactly the defaults of docs/model.md
    paper = config.load_experiment("paper")
    assert paper.model_dump(exclude={"name", "description"}) == Experiment().model_dump(exclude={"name", "description"})
    assert paper.objective.weights == (1.0, 1.0, 1.0)
    assert (paper.objective.D_clsn, paper.objective.L, paper.policy.temperature) == (100_000, 15, 5.0)
    assert paper.learning.epsilon == 1e-5 and paper.learning.episodes == 1_000_000


def test_fig1_says_it_is_a_reconstruction():
    text = (WORLDS[0].parent / "fig1.yaml").read_text(encoding="utf-8")
    comments = "\n".join(line for line in text.splitlines() if line.lstrip().startswith("#"))
    assert "reconstruction" in comments.lower()


def test_obstacle_types_are_parsed():
    text = """
arena: {width: 50, height: 50}
start: [5, 5]
goal: [45, 45]
obstacles:
  - {type: rectangle, min: [10, 10], max: [20, 15]}
  - {type: circle, center: [30, 30], radius: 4}
  - {type: polygon, vertices: [[35, 10], [45, 12], [38, 20]]}
"""
    world = config.parse(World, yaml.safe_load(text), "three.yaml")
    assert [type(o) for o in world.obstacles] == [Rectangle, Circle, Polygon]
    assert world.obstacles[0].vertices() == [(10, 10), (20, 10), (20, 15), (10, 15)]
    assert world.obstacles[1].radius == 4 and world.obstacles[2].vertices[2] == (38, 20)


# ---------------------------------------------------------------------- dump
@pytest.mark.parametrize("path", WORLDS + EXPERIMENTS, ids=[p.stem for p in WORLDS + EXPERIMENTS])
def test_dump_round_trips(path):
    model = World if path.parent.name == "worlds" else Experiment
    obj = config.parse(model, config.read_yaml(path), str(path))
    text = config.dump(obj)
    again = config.parse(model, yaml.safe_load(text), "dumped.yaml")
    assert again == obj
    assert config.dump(again) == text


def test_dump_writes_every_default():
    text = config.dump(Experiment())
    data = yaml.safe_load(text)
    assert data["objective"] == {"weights": [1.0, 1.0, 1.0], "D_clsn": 100000.0, "L": 15.0}
    assert data["reward"]["time"] == {"alpha": 0, "beta": 0, "gamma": 20, "delta": 50}
    world = yaml.safe_load(config.dump(config.parse(World, world_data(), "w.yaml")))
    assert world["candidates"] == {"v_max": 15.0, "step": 1.0}
    assert world["robot_radius"] == 0.0 and world["max_steps"] == 100


# --------------------------------------------------------------- overrides
def test_with_overrides_applies_values():
    base = config.load_experiment("paper")
    exp = config.with_overrides(base, weights=(2.0, 0.5, 3.0), temperature=0.25, seed=42)
    assert exp.objective.weights == (2.0, 0.5, 3.0)
    assert exp.policy.temperature == 0.25
    assert exp.learning.seed == 42
    # everything else unchanged, and the input untouched (frozen)
    assert exp.learning.episodes == base.learning.episodes
    assert exp.reward == base.reward
    assert base.policy.temperature == 5.0 and base.learning.seed == 0
    # None keeps a value
    assert config.with_overrides(base, weights=None, temperature=None, seed=None) == base
    assert config.with_overrides(base, episodes=10, epsilon=0.1, batch=4).learning.batch == 4


@pytest.mark.parametrize(
    "changes, field",
    [
        ({"temperature": -1}, "--temperature"),
        ({"temperature": 0}, "--temperature"),
        ({"temperature": "hot"}, "--temperature"),
        ({"seed": -1}, "--seed"),
        ({"weights": (1.0, 2.0)}, "--weights"),
        ({"weights": (1.0, math.nan, 2.0)}, "--weights[1]"),
        ({"episodes": 0}, "--episodes"),
    ],
)
def test_with_overrides_rejects_bad_values(changes, field):
    """A bad flag is reported under the flag's name, not the YAML path it overrides."""
    with pytest.raises(PathplanError) as info:
        config.with_overrides(Experiment(), **changes)
    assert f"`{field}" in str(info.value)
    assert "command-line options" in str(info.value)


def test_a_validation_error_carries_each_fields_path():
    """Errors as data: the path of every field at fault, not only a sentence naming it."""
    from pathplan_cli.config.messages import InvalidConfig

    with pytest.raises(InvalidConfig) as info:
        config.parse(Experiment, {"learning": {"epsilon": -1, "sede": 1}, "policy": {"temperature": 0}}, "x.yaml")
    locs = sorted(p.loc for p in info.value.problems)
    assert locs == [("learning", "epsilon"), ("learning", "sede"), ("policy", "temperature")]
    assert info.value.source == "x.yaml" and "`learning.epsilon`" in str(info.value)


@pytest.mark.parametrize(
    "field, flag",
    [
        ({"kind": "robot", "cells": [2, 2]}, "`--weight-field`: `cells`: a `robot` field"),
        ({"cells": [0, 4]}, "`--weight-field NX`: Input should be greater than or equal to 1"),
        ({"cells": [4, 65]}, "`--weight-field NY`: Input should be less than or equal to 64"),
    ],
)
def test_an_override_error_is_named_by_the_flag_its_field_path_maps_to(field, flag):
    """The flag comes from the field's path: the weight field's is --weight-field (never --weight_field)."""
    with pytest.raises(PathplanError) as info:
        config.with_overrides(Experiment(), weight_field=field)
    assert flag in str(info.value) and "weight_field" not in str(info.value)


@pytest.mark.parametrize("doc", [{"max_steps": True}, {"goal_radius": "3"}, {"arena": {"width": True, "height": 10}}])
def test_booleans_and_strings_are_not_numbers(doc):
    base = {"arena": {"width": 10, "height": 10}, "start": [1, 1], "goal": [5, 5]}
    merged = {**base, **doc}
    with pytest.raises(PathplanError, match="x.yaml"):
        config.parse(World, merged, "x.yaml")


def test_parse_weights():
    assert config.parse_weights("1,2,3") == (1.0, 2.0, 3.0)
    assert config.parse_weights(" 1.5 , -2 ,3e-1") == (1.5, -2.0, 0.3)
    for bad in ("1,2", "1,2,3,4", "a,b,c", "1,2,inf", "1,nan,2", ""):
        with pytest.raises(PathplanError, match="--weights"):
            config.parse_weights(bad)


@pytest.mark.parametrize(
    "vertices, needle",
    [
        ([[40, 40], [60, 40], [50, 50], [60, 60], [40, 60], [50, 50]], "a vertex is repeated"),
        ([[40, 40], [60, 40], [60, 60], [50, 40]], "edge 0 meets edge 2"),  # an edge lying along another
        ([[40, 40], [60, 40], [50, 40], [50, 60]], "fold back"),  # adjacent edges overlapping
        ([[40, 40], [60, 40], [60, 60], [50, 40], [40, 60]], "meets"),  # a vertex touching an edge
    ],
)
def test_polygons_that_touch_or_overlap_themselves_are_not_simple(vertices, needle):
    doc = {"arena": {"width": 100, "height": 100}, "start": [1, 1], "goal": [99, 99]}
    doc["obstacles"] = [{"type": "polygon", "vertices": vertices}]
    with pytest.raises(PathplanError, match=needle):
        config.parse(World, doc, "x.yaml")


def test_a_concave_polygon_is_simple():
    u = [[70, 40], [100, 40], [100, 110], [70, 110], [70, 100], [90, 100], [90, 50], [70, 50]]
    poly = Polygon(type="polygon", vertices=u)
    assert len(poly.vertices) == 8
