"""A team run's log read back: every ``/path`` has every robot (docs/log-schema.md)."""

from __future__ import annotations

from pathlib import Path

import pytest
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from mcap.reader import make_reader
from runs_helpers import invoke

from pathplan_cli.runlog import read_log
from pathplan_cli.runlog.files import log_files

ROOT = Path(__file__).resolve().parents[1]
SWAP = ROOT / "worlds" / "teams" / "team_swap.yaml"
TEAM = ROOT / "experiments" / "team.yaml"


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
