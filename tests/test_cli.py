"""The CLI on tiny budgets: output contracts, exit codes, reproducibility."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from pathplan_cli.cli.app import app

runner = CliRunner()


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args])


def plan_json(*args):
    res = invoke("plan", *args, "--json")
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


def test_plan_json_has_the_documented_fields():
    doc = plan_json("--deterministic")
    for key in (
        "trajectory",
        "velocities",
        "arrived",
        "arrival_time",
        "collision_steps",
        "min_clearance",
        "R",
        "R_time",
        "R_dist",
        "weights",
    ):
        assert key in doc
    assert len(doc["trajectory"]) == len(doc["velocities"]) + 1
    assert doc["arrived"] == (doc["arrival_time"] is not None)
    # r_{t+1} = r_t + v_t
    for (x0, y0), (vx, vy), (x1, y1) in zip(doc["trajectory"], doc["velocities"], doc["trajectory"][1:]):
        assert (x0 + vx, y0 + vy) == (x1, y1)
    assert 0.0 <= doc["R"] <= 10.0
    assert doc["R"] == pytest.approx(0.5 * doc["R_time"] + 0.5 * doc["R_dist"])


def test_plan_deterministic_is_reproducible_and_stochastic_follows_the_seed():
    assert plan_json("--deterministic") == plan_json("--deterministic")
    a = plan_json("--seed", 1)
    assert a == plan_json("--seed", 1)
    others = [plan_json("--seed", s)["trajectory"] for s in (2, 3, 4)]
    assert any(t != a["trajectory"] for t in others)


def test_weights_flag_overrides_the_experiment():
    doc = plan_json("--deterministic", "--weights", "2,1,3")
    assert doc["weights"] == [2.0, 1.0, 3.0]


def test_plan_works_from_any_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = invoke("plan", "--deterministic")
    assert res.exit_code == 0, res.output
    assert "fig1" in res.stdout
    assert invoke("worlds").exit_code == 0


def test_steps_table_shows_every_step():
    res = invoke("plan", "--deterministic", "--steps")
    assert res.exit_code == 0
    doc = plan_json("--deterministic", "--steps")
    assert len(doc["steps_table"]) == len(doc["velocities"])
    row = doc["steps_table"][0]
    assert row["E_v"] == pytest.approx(sum(w * row[k] for w, k in zip(doc["weights"], ("E_goal", "E_smth", "E_clsn"))))
    assert row["alt_E_v"] >= row["E_v"]  # deterministic: the chosen action is the argmin


BAD_WORLDS = {
    "missing field": ("arena: {width: 10, height: 10}\nstart: [1, 1]\n", "goal"),
    "wrong type": ("arena: {width: ten, height: 10}\nstart: [1, 1]\ngoal: [5, 5]\n", "arena.width"),
    "negative radius": (
        "arena: {width: 10, height: 10}\nstart: [1, 1]\ngoal: [5, 5]\nobstacles:\n  - {type: circle, center: [7, 7], radius: -1}\n",
        "obstacles[0].radius",
    ),
    "start inside obstacle": (
        "arena: {width: 10, height: 10}\nstart: [3, 3]\ngoal: [8, 8]\nobstacles:\n  - {type: rectangle, min: [2, 2], max: [4, 4]}\n",
        "start",
    ),
    "unknown key": (
        "arena: {width: 10, height: 10}\nstart: [1, 1]\ngoal: [5, 5]\nmax_step: 10\n",
        "did you mean `max_steps`",
    ),
    "not yaml": ("arena: [unclosed\n  - : :\n", "not valid YAML"),
}


@pytest.mark.parametrize("case", sorted(BAD_WORLDS))
def test_bad_world_exits_2_with_a_message_naming_the_problem(tmp_path, case):
    text, needle = BAD_WORLDS[case]
    f = tmp_path / "bad.yaml"
    f.write_text(text)
    res = invoke("plan", f)
    assert res.exit_code == 2, res.output
    assert needle in res.stderr
    assert str(f) in res.stderr
    assert "Traceback" not in res.output


def test_bad_experiment_and_bad_flags_exit_2(tmp_path):
    f = tmp_path / "exp.yaml"
    f.write_text("objective: {wieghts: [1, 1, 1]}\n")
    res = invoke("plan", "-e", f)
    assert res.exit_code == 2 and "did you mean `weights`" in res.stderr
    assert invoke("plan", "--weights", "1,2").exit_code == 2
    assert invoke("plan", "--temperature", "-1").exit_code == 2
    assert invoke("plan", "--deterministic", "--temperature", "3").exit_code == 2
    assert invoke("plan", tmp_path / "missing.yaml").exit_code == 2


def test_plan_plot_writes_a_png_of_the_path(tmp_path):
    png = tmp_path / "new" / "dir" / "path.png"  # directories are made as needed
    res = invoke("plan", "--deterministic", "--plot", png)
    assert res.exit_code == 0, res.output
    from PIL import Image

    with Image.open(png) as im:
        assert im.format == "PNG" and im.size[0] >= 400 and im.size[1] >= 300
        assert len(np.unique(np.asarray(im.convert("L")))) > 10  # something was drawn


def test_version_prints_the_package_version():
    from pathplan_cli import __version__

    res = invoke("--version")
    assert res.exit_code == 0
    assert res.stdout == f"pathplan {__version__}\n"


def test_sigterm_outside_learn_exits_130(tmp_path):
    import signal
    import subprocess
    import sys

    f = tmp_path / "odd.yaml"  # a lattice the kernel cannot tabulate: a slow loop, and a note when it starts
    f.write_text("arena: {width: 10, height: 10}\nstart: [2, 5]\ngoal: [8, 5]\ncandidates: {v_max: 1, step: 0.3}\n")
    cmd = [sys.executable, "-m", "pathplan_cli", "evaluate", str(f), "--episodes", "100000000"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert "note:" in proc.stderr.readline()  # the episodes are running now
    proc.send_signal(signal.SIGTERM)
    proc.communicate(timeout=60)
    assert proc.returncode == 130


@pytest.mark.parametrize(
    "command, says", [("plan", "Replace an existing --plot file."), ("replay", "--gif or --export-csv")]
)
def test_force_help_says_what_it_does_for_the_command(command, says):
    res = CliRunner().invoke(app, [command, "--help"], env={"COLUMNS": "250"}, terminal_width=250)
    line = next(ln for ln in res.output.splitlines() if "--force" in ln)
    assert says in line and "learn" not in line, line


def test_evaluate_json_has_one_level_of_weights():
    res = invoke("evaluate", "-n", 5, "--json")
    assert res.exit_code == 0, res.output
    doc = json.loads(res.output)
    assert set(doc) == {"world", "temperature", "episodes", "weights", "deterministic", "stochastic", "lower_bound"}
    assert doc["weights"] == [1.0, 1.0, 1.0] and doc["stochastic"]["episodes"] == 5
