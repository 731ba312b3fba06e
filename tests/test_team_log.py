"""A team run's log read back: every ``/path`` has every robot (docs/log-schema.md), Fig. 4 draws
every weight, each named in its legend, ``replay --episode`` shows every robot, ``replay
--export-csv`` has a row per robot per episode (docs/cli.md)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
import yaml
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from mcap.reader import make_reader
from runs_helpers import invoke, make_run

from pathplan_cli.runlog import read_log
from pathplan_cli.runlog.files import log_files

ROOT = Path(__file__).resolve().parents[1]
SWAP = ROOT / "worlds" / "teams" / "team_swap.yaml"
TEAM = ROOT / "experiments" / "team.yaml"
TOGETHER_EXP = ROOT / "experiments" / "team_together.yaml"


@pytest.fixture(scope="module")
def swap_run(tmp_path_factory) -> Path:
    """50 episodes of team_swap, a /path every 20th: episodes 0, 20, 40 and the last, 49."""
    out = tmp_path_factory.mktemp("swap") / "run"
    res = invoke("learn", SWAP, "-e", TEAM, "-n", 50, "--path-every", 20, "--out", out, "--quiet", "--no-plots")
    assert res.exit_code == 0, res.output
    return out


@pytest.fixture(scope="module")
def together_run(tmp_path_factory) -> Path:
    """30 episodes of team_together (attraction) with per-robot weights."""
    tmp = tmp_path_factory.mktemp("together")
    exp = yaml.safe_load(TOGETHER_EXP.read_text())
    exp["objective"]["weight_field"] = {"kind": "robot"}
    (tmp / "e.yaml").write_text(yaml.safe_dump(exp))
    res = invoke(
        "learn", "team_together", "-e", tmp / "e.yaml", "-n", 30, "--out", tmp / "run", "--quiet", "--no-plots"
    )
    assert res.exit_code == 0, res.output
    return tmp / "run"


def path_messages(run: Path) -> list[SceneUpdate]:
    (f,) = log_files(run)
    with open(f, "rb") as fh:
        return [SceneUpdate.FromString(m.data) for _s, _c, m in make_reader(fh).iter_messages(topics=["/path"])]


def test_every_path_message_of_a_team_run_draws_every_robot(swap_run):
    paths = path_messages(swap_run)
    episodes = [int(next(kv.value for kv in p.entities[0].metadata if kv.key == "episode")) for p in paths]
    assert episodes == [0, 20, 40, 49]
    log = read_log(swap_run)
    for k, p in zip(episodes, paths, strict=True):
        (entity,) = p.entities
        robots = log.episode(k)["robots"]
        assert len(entity.lines) == len(robots) == 2, f"episode {k}"
        for line, robot in zip(entity.lines, robots, strict=True):  # each line is that robot's path
            assert [(q.x, q.y) for q in line.points] == [tuple(xy) for xy in robot["trajectory"]]


def legend_lines(fig) -> dict:
    (ax,) = fig.axes
    handles, labels = ax.get_legend_handles_labels()
    assert [t.get_text() for t in ax.get_legend().get_texts()] == labels
    return dict(zip(labels, handles, strict=True))


def test_fig4_of_a_team_draws_and_names_every_weight(swap_run, together_run):
    import matplotlib.pyplot as plt

    from pathplan_cli.analysis.plots import weights_figure

    log = read_log(swap_run)
    fig = weights_figure(log)
    lines = legend_lines(fig)
    assert list(lines) == ["b1 (E_goal)", "b2 (E_smth)", "b3 (E_clsn)", "b_rep (E_rep)"]
    last = log.episode(49)  # the message itself, through protobuf
    for label, want in zip(lines, [*last["b_after"], last["interaction_b_after"][0]], strict=True):
        y = lines[label].get_ydata()
        assert y[0] == 1.0 and y[-1] == want, label
    assert lines["b_rep (E_rep)"].get_ydata()[-1] != 1.0  # learning moved it: a real curve, not the start
    plt.close(fig)
    # the attraction of team_together, with per-robot weights: robot 0's row, and the title says so
    fig = weights_figure(read_log(together_run))
    assert list(legend_lines(fig)) == ["b1 (E_goal)", "b2 (E_smth)", "b3 (E_clsn)", "b_att (E_att)"]
    assert "robot 0 (upper)'s row" in fig.axes[0].get_title()
    plt.close(fig)


def test_fig4_of_one_robot_names_its_three_weights(tmp_path):
    import matplotlib.pyplot as plt

    from pathplan_cli.analysis.plots import weights_figure

    fig = weights_figure(read_log(make_run(tmp_path, 30)))
    assert list(legend_lines(fig)) == ["b1 (E_goal)", "b2 (E_smth)", "b3 (E_clsn)"]
    assert "robot 0" not in fig.axes[0].get_title()
    plt.close(fig)


def test_replay_episode_shows_every_robots_table(swap_run):
    ep = read_log(swap_run).episode(49)
    res = invoke("replay", swap_run, "--episode", 49)
    assert res.exit_code == 0, res.output
    from pathplan_cli.cli.render import pt

    for r in ep["robots"]:
        assert f"episode 49, robot {r['name']}" in res.output
        assert " ".join(pt(p) for p in r["trajectory"][:2]) in res.output  # that robot's path
    assert "episode 49, the team" in res.output and "b_rep after" in res.output
    res = invoke("replay", swap_run, "--json")  # the summary's weights: every one, b_rep too
    summ = json.loads(res.stdout)["summary"]
    assert summ["b_initial"] == [1, 1, 1, 1]
    assert summ["b_final"] == json.loads((swap_run / "weights.json").read_text())["final"]


def test_export_csv_has_a_row_per_robot_per_episode(swap_run, tmp_path):
    log = read_log(swap_run)
    res = invoke("replay", swap_run, "--export-csv", tmp_path / "e.csv")
    assert res.exit_code == 0, res.output
    with open(tmp_path / "e.csv", newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 2 * len(log)
    assert [(r["index"], r["robot"]) for r in rows[:4]] == [("0", "east"), ("0", "west"), ("1", "east"), ("1", "west")]
    for k in (0, 17, 49):
        ep = log.episode(k)
        for r, rob in zip(rows[2 * k : 2 * k + 2], ep["robots"], strict=True):
            assert r["robot"] == rob["name"]
            assert float(r["R"]) == rob["R"] and float(r["min_clearance"]) == rob["min_clearance"]
            assert int(r["steps"]) == len(rob["trajectory"]) - 1
            assert r["arrived"] == str(int(rob["arrived"]))
            assert int(r["n_collisions"]) == len(rob["collision_steps"])
            assert float(r["b1_after"]) == ep["b_after"][0]  # the shared weights
    team_R = [(float(a["R"]) + float(b["R"])) / 2 for a, b in zip(rows[0::2], rows[1::2], strict=True)]
    assert team_R == pytest.approx(log.R.tolist(), abs=1e-12)  # experiments/team.yaml: the mean of the robots'


def test_export_csv_of_per_robot_weights_gives_robot_0s_row_only(together_run, tmp_path):
    log = read_log(together_run)
    res = invoke("replay", together_run, "--export-csv", tmp_path / "p.csv")
    assert res.exit_code == 0, res.output
    with open(tmp_path / "p.csv", newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["robot"] for r in rows[:2]] == ["upper", "lower"]
    upper, lower = rows[0::2], rows[1::2]
    assert [float(r["b1_after"]) for r in upper] == log.b_after[:, 0].tolist()  # the log holds robot 0's row
    assert {r["b1_after"] for r in lower} == {r["e3"] for r in lower} == {""}  # not the other robots'
    assert all(r["R"] for r in lower)


def test_export_csv_of_one_robot_names_it(tmp_path):
    run = make_run(tmp_path, 40)
    log = read_log(run)
    res = invoke("replay", run, "--export-csv", tmp_path / "one.csv")
    assert res.exit_code == 0, res.output
    with open(tmp_path / "one.csv", newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["robot"] for r in rows] == ["robot"] * len(log) == ["robot"] * 40
    assert [float(r["R"]) for r in rows] == log.R.tolist()
    assert [int(r["index"]) for r in rows] == log.index.tolist()
