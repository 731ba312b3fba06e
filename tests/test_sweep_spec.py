"""The sweep spec: expansion into runs, names, and every bad input rejected (exit 2) before any run starts."""

from pathlib import Path

import pytest
from typer.testing import CliRunner

from pathplan_cli.cli.app import app
from pathplan_cli.config import load_sweep
from pathplan_cli.errors import PathplanError

runner = CliRunner()

SMALL = """
name: {name}
arena: {{width: 60, height: 40}}
start: [8, 20]
goal: [52, 20]
goal_radius: 3
candidates: {{v_max: 4, step: 1}}
max_steps: 40
obstacles:
  - {{type: polygon, vertices: [[28, 14], [34, 21], [27, 24]]}}
"""


def write_spec(tmp_path: Path, body: str) -> Path:
    (tmp_path / "worlds").mkdir(exist_ok=True)
    for n in ("a", "b"):
        (tmp_path / "worlds" / f"{n}.yaml").write_text(SMALL.format(name=n))
    f = tmp_path / "spec.yaml"
    f.write_text(body)
    return f


GOOD = """
name: t
worlds: ["worlds/*.yaml"]
episodes: 2000
grid:
  learning.seed: [0, 1]
zip:
  - {policy.temperature: [2, 5.5], learning.epsilon: [1.0e-5, 2.0e-5]}
"""


def test_grid_times_zip_times_worlds(tmp_path):
    sw = load_sweep(write_spec(tmp_path, GOOD))
    assert len(sw.points) == 2 * 2 * 2
    assert sw.keys == ["learning.seed", "policy.temperature", "learning.epsilon"]
    names = [p.name for p in sw.points]
    assert names[0] == "a/seed=0_temperature=2_epsilon=1e-05"
    assert "b/seed=1_temperature=5.5_epsilon=2e-05" in names
    p = sw.points[-1]
    assert p.experiment.learning.episodes == 2000 and p.experiment.policy.temperature == 5.5
    assert p.experiment.learning.seed == 1 and p.world.name == "b"


def test_bundled_world_and_inline_experiment(tmp_path):
    body = (
        "worlds: [fig1]\nexperiment: {learning: {episodes: 500}}\ngrid: {objective.weights: [[1, 1, 1], [2, 1, 1]]}\n"
    )
    sw = load_sweep(write_spec(tmp_path, body))
    assert [p.name for p in sw.points] == ["fig1/weights=1,1,1", "fig1/weights=2,1,1"]
    assert sw.points[1].experiment.objective.weights == (2.0, 1.0, 1.0)
    assert sw.points[0].experiment.learning.episodes == 500


BAD = {
    "unknown top-level key": (GOOD.replace("episodes:", "episods:"), "did you mean `episodes`"),
    "unknown grid key": (GOOD.replace("learning.seed:", "learning.sed:"), "did you mean `learning.seed`"),
    "unknown section": (GOOD.replace("learning.seed:", "lerning.seed:"), "did you mean `learning`"),
    "a section, not a key": (GOOD.replace("learning.seed: [0, 1]", "learning: [0]"), "is a section"),
    "empty grid": ("worlds: [fig1]\ngrid: {}\n", "the grid is empty"),
    "empty axis": ("worlds: [fig1]\ngrid: {learning.seed: []}\n", "grid.learning.seed"),
    "glob matching nothing": (GOOD.replace("worlds/*.yaml", "nowhere/*.yaml"), "matches no file"),
    "missing world": ("worlds: [no_such_world]\ngrid: {learning.seed: [0]}\n", "no_such_world"),
    "bad value": (GOOD.replace("[2, 5.5]", "[2, -1]"), "policy.temperature"),
    "zip of unequal lengths": (GOOD.replace("[2, 5.5]", "[2, 5.5, 7]"), "one length"),
    "key swept twice": (GOOD.replace("policy.temperature", "learning.seed"), "swept twice"),
}


@pytest.mark.parametrize("case", list(BAD), ids=list(BAD))
def test_bad_specs_are_rejected_with_a_clear_message(tmp_path, case):
    body, expected = BAD[case]
    with pytest.raises(PathplanError, match="spec.yaml") as info:
        load_sweep(write_spec(tmp_path, body))
    assert expected in str(info.value)


def test_a_world_that_fails_validation_exits_2_before_any_run(tmp_path):
    spec = write_spec(tmp_path, GOOD)
    (tmp_path / "worlds" / "b.yaml").write_text(SMALL.format(name="b").replace("start: [8, 20]", "start: [80, 20]"))
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(tmp_path / "out")])
    assert res.exit_code == 2, res.output
    assert "b.yaml" in res.output and "outside the arena" in res.output
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    "args, expected",
    [
        (["--workers", "0"], "--workers: must be at least 1"),
        (["--address", "ray://x:10001"], "--address needs --executor ray"),
    ],
)
def test_bad_options_exit_2(tmp_path, args, expected):
    spec = write_spec(tmp_path, GOOD)
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(tmp_path / "out"), *args])
    assert res.exit_code == 2, res.output
    assert expected in res.output
    assert not (tmp_path / "out").exists()


def test_ray_executor_without_ray_exits_2(tmp_path):
    import subprocess
    import sys

    spec = write_spec(tmp_path, GOOD)
    code = (
        "import sys; sys.modules['ray'] = None\n"  # as if Ray were not installed
        "from pathplan_cli.cli.app import main\n"
        f"sys.argv = ['pathplan', 'sweep', {str(spec)!r}, '--executor', 'ray', '--out', {str(tmp_path / 'out')!r}]\n"
        "main()\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert res.returncode == 2, res.stderr
    assert "Ray is not installed: pip install 'pathplan[ray]'" in res.stderr
    assert not (tmp_path / "out").exists()


def test_the_bundled_specs_load():
    repo = Path(__file__).resolve().parent.parent
    sw = load_sweep(repo / "experiments" / "sweeps" / "seeds.yaml")
    assert [p.name for p in sw.points][:2] == ["fig1/seed=0", "fig1/seed=1"] and len(sw.points) == 6
    suite = repo / "experiments" / "sweeps" / "suite.yaml"
    if list((repo / "worlds" / "suite").glob("*.yaml")):
        assert len(load_sweep(suite).points) >= 150  # at least 50 worlds x 3 seeds
    else:  # the generated suite is not in this tree yet: the spec says so, it does not run empty
        with pytest.raises(PathplanError, match="matches no file"):
            load_sweep(suite)


def test_a_folder_beside_the_spec_does_not_hide_a_bundled_experiment_or_world(tmp_path):
    (tmp_path / "paper").mkdir()  # e.g. a sweep's output folder named like the experiment
    (tmp_path / "fig1").mkdir()
    spec = tmp_path / "s.yaml"
    spec.write_text("worlds: [fig1]\nexperiment: paper\ngrid: {learning.seed: [0]}\n")
    sw = load_sweep(spec)
    assert sw.points[0].experiment.name == "paper" and sw.points[0].world.name == "fig1"


def test_an_optional_section_is_swept_whole_and_names_its_runs_by_its_values(tmp_path):
    spec = tmp_path / "s.yaml"
    spec.write_text("worlds: [fig1]\ngrid: {objective.weight_field: [null, {cells: [2, 3]}]}\n")
    sw = load_sweep(spec)
    assert [p.name for p in sw.points] == ["fig1/weight_field=None", "fig1/weight_field=cells-2,3"]
    assert sw.points[0].experiment.objective.weight_field is None
    assert sw.points[1].experiment.objective.weight_field.cells == (2, 3)
