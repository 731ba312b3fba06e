"""A team run's log read back: every ``/path`` has every robot (docs/log-schema.md), and Fig. 4
draws every weight, each named in its legend."""

from __future__ import annotations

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


def test_fig4_of_a_team_draws_and_names_every_weight(swap_run, tmp_path):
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
    exp = yaml.safe_load(TOGETHER_EXP.read_text())
    exp["objective"]["weight_field"] = {"kind": "robot"}
    (tmp_path / "e.yaml").write_text(yaml.safe_dump(exp))
    out = tmp_path / "together"
    res = invoke("learn", "team_together", "-e", tmp_path / "e.yaml", "-n", 30, "--out", out, "--quiet", "--no-plots")
    assert res.exit_code == 0, res.output
    fig = weights_figure(read_log(out))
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
