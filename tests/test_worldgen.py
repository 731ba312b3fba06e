"""Generated worlds: valid, solvable (checked independently of the search), deterministic, measured."""

import importlib
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from pathplan_cli import config
from pathplan_cli.cli.app import app
from pathplan_cli.core.candidates import candidate_set
from pathplan_cli.core.geometry import Geometry
from pathplan_cli.worldgen import metrics, rank, read_index, shortest_path
from pathplan_cli.worldgen.generate import MIN_SEPARATION

REPO = Path(__file__).resolve().parents[1]
SUITE = REPO / "worlds" / "suite"
SUITE_SEED = 2024  # the seed in worlds/suite/README.md
runner = CliRunner()


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args])


@pytest.fixture(scope="module")
def batch(tmp_path_factory) -> Path:
    """Three worlds with the suite's seed, made by the CLI."""
    out = tmp_path_factory.mktemp("a") / "suite"
    res = invoke("worlds", "generate", "--n", 3, "--seed", SUITE_SEED, "--out", out)
    assert res.exit_code == 0, res.output
    return out


def room(obstacles=(), start=(10, 10), goal=(90, 50)) -> config.World:
    return config.parse(
        config.World,
        {
            "arena": {"width": 100, "height": 60},
            "start": list(start),
            "goal": list(goal),
            "goal_radius": 2,
            "candidates": {"v_max": 10, "step": 1},
            "obstacles": list(obstacles),
        },
        "test",
    )


def check_path(world: config.World, positions: np.ndarray) -> None:
    """The path, segment by segment, against the world's Geometry and candidate set."""
    geom = Geometry.from_world(world)
    assert np.array_equal(positions[0], world.start)
    assert np.hypot(*(positions[-1] - np.array(world.goal))) <= world.goal_radius
    moves = {tuple(v) for v in candidate_set(world.candidates.v_max, world.candidates.step)}
    for a, b in zip(positions[:-1], positions[1:]):
        assert tuple(b - a) in moves
        assert geom.segment_clearance(a[None], b[None])[0] > 1e-6


def test_generated_worlds_are_valid_solvable_and_far_apart(batch):
    files = sorted(batch.glob("suite-*.yaml"))
    assert [f.name for f in files] == ["suite-000.yaml", "suite-001.yaml", "suite-002.yaml"]
    for f in files:
        w = config.load_world(f)  # the ordinary loader: passes the world validation
        assert w.candidates.step == 1 and w.start == tuple(map(int, w.start)) and w.goal == tuple(map(int, w.goal))
        assert w.obstacles
        diag = np.hypot(w.arena.width, w.arena.height)
        assert np.hypot(w.goal[0] - w.start[0], w.goal[1] - w.start[1]) >= MIN_SEPARATION * diag
        path = shortest_path(w)
        assert path is not None
        check_path(w, path.positions)
        assert w.max_steps == int(np.ceil(3 * path.length / w.candidates.v_max))


def test_index_lists_every_world_with_its_metrics(batch):
    rows = read_index(batch)
    assert [r["file"] for r in rows] == ["suite-000.yaml", "suite-001.yaml", "suite-002.yaml"]
    assert sorted(r["difficulty_rank"] for r in rows) == [1, 2, 3]
    for r in rows:
        w = config.load_world(batch / r["file"])
        m = metrics(w, shortest_path(w))
        assert r["density"] == pytest.approx(m["density"], abs=1e-4)
        assert r["tortuosity"] >= 1.0 and r["path_min_clearance"] > 0
        assert f"tortuosity {m['tortuosity']:.3f}" in w.description


def test_generation_is_deterministic_and_reproduces_the_shipped_suite(batch, tmp_path):
    again = tmp_path / "suite"
    res = invoke("worlds", "generate", "--n", 3, "--seed", SUITE_SEED, "--out", again)
    assert res.exit_code == 0, res.output
    for f in sorted(batch.glob("suite-*.yaml")):
        assert (again / f.name).read_bytes() == f.read_bytes()
        assert (SUITE / f.name).read_bytes() == f.read_bytes(), f"{f.name} differs from the shipped suite"
    assert (again / "index.csv").read_bytes() == (batch / "index.csv").read_bytes()


def test_a_wall_across_the_room_is_unsolvable():
    wall = {"type": "rectangle", "min": [45, -1], "max": [55, 61]}
    assert shortest_path(room([wall])) is None
    gap = {"type": "rectangle", "min": [45, 20], "max": [55, 61]}  # open below y = 20
    path = shortest_path(room([gap]))
    assert path is not None
    check_path(room([gap]), path.positions)
    assert path.positions[:, 1].min() < 20


def test_an_unsolvable_draw_is_drawn_again(monkeypatch):
    """The first draw gets a wall across the room between the corners: generate throws it away."""
    gen = importlib.import_module("pathplan_cli.worldgen.generate")  # the module, not its function
    p = gen.Params(width=60, height=60, density=(0.05, 0.05))
    wall = {"type": "rectangle", "min": [25, -1], "max": [35, 61]}  # start and goal are in opposite corners
    real, draws = gen._clutter, []

    def clutter(*args):
        draws.append(real(*args))
        return draws[-1] + [wall] if len(draws) == 1 else draws[-1]

    monkeypatch.setattr(gen, "_clutter", clutter)
    made = gen.generate(0, 0, p, "w")
    assert len(draws) == 2
    assert len(made.world.obstacles) == len(draws[1])  # the second draw, without the wall
    assert shortest_path(made.world) is not None


def test_a_segment_that_cuts_a_corner_is_not_an_edge():
    # both ends clear, the segment through the triangle's tip not: the path must go around
    w = room([{"type": "polygon", "vertices": [[48, 0], [52, 0], [50, 30]]}], start=(45, 5), goal=(55, 5))
    path = shortest_path(w)
    check_path(w, path.positions)
    assert path.positions[:, 1].max() > 30


def test_metrics_of_an_empty_room():
    w = room()
    m = metrics(w, shortest_path(w))
    assert m["density"] == 0 and m["dispersion"] == 0
    assert m["tortuosity"] == pytest.approx(1.0, abs=0.01)
    assert m["straight_distance"] == pytest.approx(np.hypot(80, 40), abs=2.0)
    assert m["path_min_clearance"] > 0


def test_rank_orders_by_difficulty():
    easy = {"path_min_clearance": 5, "path_mean_clearance": 20, "tortuosity": 1.0, "density": 0.05}
    hard = {"path_min_clearance": 0.1, "path_mean_clearance": 3, "tortuosity": 1.3, "density": 0.3}
    mid = {"path_min_clearance": 1, "path_mean_clearance": 10, "tortuosity": 1.1, "density": 0.15}
    assert rank([hard, easy, mid]) == [3, 1, 2]


@pytest.mark.parametrize(
    "args, message",
    [
        (["--n", 0], "--n must lie in [1,"),
        (["--n", 2, "--density", 2], "--density must lie in [0, 0.5]"),
        (["--n", 2, "--density", "0.3,0.1"], "--density must lie in"),
        (["--n", 2, "--size", "150"], "--size: expected 2"),
        (["--n", 2, "--v-max", 0], "--v-max must lie in"),
    ],
)
def test_bad_input_exits_2_before_writing(tmp_path, args, message):
    out = tmp_path / "out"
    res = invoke("worlds", "generate", "--seed", 0, "--out", out, *args)
    assert res.exit_code == 2, res.output
    assert message in res.output
    assert not out.exists()


def test_a_non_empty_out_needs_force(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep me")
    res = invoke("worlds", "generate", "--n", 1, "--seed", 0, "--out", out)
    assert res.exit_code == 2 and "pass --force" in res.output
    res = invoke("worlds", "generate", "--n", 1, "--seed", 0, "--out", out, "--force", "--density", "0.05")
    assert res.exit_code == 0, res.output
    assert (out / "mine-000.yaml").is_file() and (out / "notes.txt").read_text() == "keep me"


def test_worlds_lists_the_bundled_worlds_not_the_suite():
    for args in (["worlds"], ["worlds", "list"]):
        res = invoke(*args)
        assert res.exit_code == 0, res.output
        assert "fig1" in res.stdout and "u_trap" in res.stdout
        assert "suite-000" not in res.stdout


def test_figure_of_a_batch(batch, tmp_path):
    png = tmp_path / "sample.png"
    res = invoke("worlds", "figure", batch, "--out", png, "--count", 2)
    assert res.exit_code == 0, res.output
    assert png.stat().st_size > 10_000
    res = invoke("worlds", "figure", tmp_path / "nothing", "--out", tmp_path / "other.png")
    assert res.exit_code == 2 and "index.csv" in res.output
    assert not (tmp_path / "other.png").exists()
