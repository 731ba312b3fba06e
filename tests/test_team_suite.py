"""Generated team worlds (`worlds generate --robots`): valid, each robot solvable alone, the families'
layouts, hand-checked metrics, reproducible bytes, refused inputs, and a shipped world run as a team."""

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from runs_helpers import invoke, refused

from pathplan_cli import config
from pathplan_cli.core.candidates import candidate_set
from pathplan_cli.core.geometry import Geometry
from pathplan_cli.worldgen import read_index, shortest_path
from pathplan_cli.worldgen.lattice import LatticePath
from pathplan_cli.worldgen.teams import FAMILIES, crossings, solo

REPO = Path(__file__).resolve().parents[1]
SUITE = REPO / "worlds" / "team-suite"
SUITE_ARGS = ["--seed", 2026, "--robots", "2,8"]  # worlds/team-suite/README.md's command, but --n


def generate(out: Path, n: int, *args) -> Path:
    res = invoke("worlds", "generate", "--n", n, "--out", out, *args)
    assert res.exit_code == 0, res.output
    return out


@pytest.fixture(scope="module")
def batch(tmp_path_factory) -> Path:
    """The first five worlds of the shipped suite's command: the four families, then the first again."""
    return generate(tmp_path_factory.mktemp("t") / "team-suite", 5, *SUITE_ARGS)


def walk(world: config.World, robot: int, positions: np.ndarray) -> None:
    """A robot's path, move by move, against the world's Geometry at its radius and the candidate set."""
    r = world.team[robot]
    geom = dataclasses.replace(Geometry.from_world(world), robot_radius=float(r.robot_radius))
    assert np.array_equal(positions[0], r.start)
    assert np.hypot(*(positions[-1] - np.array(r.goal))) <= r.goal_radius
    moves = {tuple(v) for v in candidate_set(world.candidates.v_max, world.candidates.step)}
    for a, b in zip(positions[:-1], positions[1:]):
        assert tuple(b - a) in moves
        assert geom.segment_clearance(a[None], b[None])[0] > 0


def test_each_robot_of_a_generated_world_can_reach_its_goal_alone(batch):
    rows = read_index(batch)
    assert [r["family"] for r in rows] == [*FAMILIES, FAMILIES[0]]
    assert [int(r["robots"]) for r in rows] == [2, 2, 2, 2, 3]
    for r in rows:
        w = config.load_world(batch / r["file"])  # the ordinary validation
        assert len(w.team) == r["robots"]
        doc = yaml.safe_load((batch / r["file"]).read_text())
        lengths = []
        for k in range(len(w.team)):
            path = shortest_path(solo(doc, k, r["file"]))
            walk(w, k, path.positions)
            lengths.append(path.length)
        assert w.max_steps == int(np.ceil(3 * max(lengths) / w.candidates.v_max))


def test_the_same_command_writes_the_shipped_bytes(batch):
    for f in sorted(batch.glob("team-suite-*.yaml")):
        assert (SUITE / f.name).read_bytes() == f.read_bytes(), f"{f.name} differs from the shipped suite"


def test_the_shipped_suite_covers_every_family_and_team_size():
    rows = read_index(SUITE)
    assert len(rows) >= 30
    assert {(r["family"], int(r["robots"])) for r in rows} == {(f, n) for f in FAMILIES for n in range(2, 9)}
    for r in rows:
        w = config.load_world(SUITE / r["file"])
        assert len(w.team) == r["robots"] and w.max_steps == r["max_steps"]
        layout_holds(r["family"], w)


def layout_holds(family: str, w: config.World) -> None:
    """What each family promises of its starts and goals (and, for the corridor, its walls)."""
    s = np.array([r.start for r in w.team])
    g = np.array([r.goal for r in w.team])
    a = np.array([r.name.startswith("a") for r in w.team])
    centre = np.array([w.arena.width, w.arena.height]) / 2
    if family == "circle":  # antipodal, all on one circle
        assert np.array_equal(g, 2 * centre - s)
        radius = np.hypot(*(s - centre).T)
        assert radius.max() - radius.min() < 1.5  # integer rounding only
        return
    assert a.sum() == (len(w.team) + 1) // 2
    if family == "crossing":  # group a moves along one axis, group b along the other
        moving = g != s
        assert (moving.sum(axis=1) == 1).all()
        axis_a, axis_b = np.flatnonzero(moving[a][0]), np.flatnonzero(moving[~a][0])
        assert (moving[a] == moving[a][0]).all() and (moving[~a] == moving[~a][0]).all() and axis_a != axis_b
        return
    # swap and corridor: along one axis every robot changes sides, the groups in opposite directions
    side_s, side_g = s > centre, g > centre
    axis = [k for k in (0, 1) if (side_s[:, k] != side_g[:, k]).all()]
    assert axis, "no axis along which every robot changes sides"
    k = axis[0]
    assert len(set(side_s[a, k])) == 1 and len(set(side_s[~a, k])) == 1 and side_s[a, k][0] != side_s[~a, k][0]
    if family == "corridor":  # two walls across the arena between the sides, the corridor between them
        walls = sorted(w.obstacles[:2], key=lambda ob: ob.min[1 - k])
        span = [w.arena.height, w.arena.width][k]
        assert all(isinstance(ob, config.Rectangle) for ob in walls)
        assert walls[0].min[1 - k] == 0 and walls[1].max[1 - k] == span
        assert 6 <= walls[1].min[1 - k] - walls[0].max[1 - k] <= 10  # the corridor's width
        for ob in walls:
            assert (s[:, k] < ob.min[k]).sum() + (s[:, k] > ob.max[k]).sum() == len(s)


def test_metrics_of_a_crossing_in_an_empty_arena(tmp_path):
    """Two robots crossing, no clutter: straight axis-aligned paths, so by hand each path is the start-goal
    distance less the goal radius, the two meet, and the makespan bound is the longer over v_max."""
    out = generate(tmp_path / "x", 1, "--seed", 0, "--robots", 2, "--family", "crossing", "--density", 0)
    (row,) = read_index(out)
    w = config.load_world(out / row["file"])
    assert w.obstacles == []
    d = [np.hypot(*(np.array(r.goal) - r.start)) for r in w.team]
    reach = [x - r.goal_radius for x, r in zip(d, w.team)]
    assert row["path_length"] == pytest.approx(np.mean(reach), abs=1e-4)
    assert row["tortuosity"] == pytest.approx(1.0)
    assert row["path_crossings"] == 1
    assert row["makespan_bound"] == max(int(np.ceil(x / w.candidates.v_max)) for x in reach)
    assert row["arrival_sum_bound"] == sum(int(np.ceil(x / w.candidates.v_max)) for x in reach)
    assert row["density"] == 0


def test_crossings_counts_pairs_of_paths_that_meet():
    def path(*pts):
        return LatticePath(np.array(pts, dtype=float), 0.0, 0)

    across = path((0, 5), (10, 5))
    up = path((5, 0), (5, 10))
    beside = path((0, 7), (10, 7))
    touching = path((10, 5), (10, 9))  # starts where `across` ends
    assert crossings([across, up]) == 1
    assert crossings([across, beside]) == 0
    assert crossings([across, up, beside]) == 2
    assert crossings([across, touching]) == 1


def test_one_robot_worlds_are_unchanged_without_robots(tmp_path):
    out = generate(tmp_path / "suite", 1, "--seed", 2024)
    assert (out / "suite-000.yaml").read_bytes() == (REPO / "worlds" / "suite" / "suite-000.yaml").read_bytes()


@pytest.mark.parametrize(
    "args, words",
    [
        (["--robots", 1], ["--robots must be", "2 <= LO"]),
        (["--robots", 17], ["--robots must be", "<= 16"]),
        (["--robots", "5,3"], ["--robots must be"]),
        (["--robots", "2,x"], ["--robots: expected"]),
        (["--robots", "2.5"], ["--robots: expected whole numbers"]),
        (["--robots", 3, "--family", "triangle"], ["--family must be one of", "corridor"]),
        (["--family", "swap"], ["--family: give --robots"]),
        (["--robots", 8, "--size", "40,40"], ["--robots: the corridor family fits at most 5", "--size"]),
        (["--robots", 6, "--family", "crossing", "--size", "40,40"], ["crossing family fits at most 4"]),
        (["--robots", 3, "--density", 0.9], ["--density must lie in"]),
    ],
)
def test_bad_team_input_exits_2_before_writing(tmp_path, args, words):
    out = tmp_path / "out"
    refused(invoke("worlds", "generate", "--n", 4, "--seed", 0, "--out", out, *args), *words)
    assert not out.exists()


def test_shipped_worlds_plan_and_evaluate_as_teams():
    """The two-robot swap and the eight-robot circle of the suite, under the team experiment; evaluate's
    lower bound on the makespan is the index's."""
    rows = {r["file"]: r for r in read_index(SUITE)}
    for name in ("team-suite-000.yaml", "team-suite-026.yaml"):
        world = SUITE / name
        res = invoke("plan", world, "-e", "team", "--deterministic")
        assert res.exit_code == 0, res.output
        res = invoke("evaluate", world, "-e", "team", "-n", 20, "--json")
        assert res.exit_code == 0, res.output
        got = json.loads(res.stdout)
        assert len(got["robots"]) == rows[name]["robots"]
        assert got["stochastic"]["episodes"] == 20
        assert got["lower_bound"]["makespan"] == rows[name]["makespan_bound"]
