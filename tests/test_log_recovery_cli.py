"""Every command that reads a log says what it recovered and from which file; honest notes and tables."""

from __future__ import annotations

import numpy as np
import pytest
from runs_helpers import invoke

SMALL = """\
name: small
arena: {width: 60, height: 40}
start: [8, 20]
goal: [52, 20]
candidates: {v_max: 4, step: 1}
max_steps: 40
obstacles:
  - {type: polygon, vertices: [[28, 14], [34, 21], [27, 24]]}
"""


def flat(text: str) -> str:
    return " ".join(text.split())


@pytest.fixture(scope="module")
def damaged(tmp_path_factory):
    """A real run whose log has 64 bytes flipped in its middle (one chunk damaged, index intact)."""
    d = tmp_path_factory.mktemp("damaged")
    (d / "small.yaml").write_text(SMALL)
    res = invoke("learn", d / "small.yaml", "-n", 5000, "-o", d / "run", "-q", "--no-plots")
    assert res.exit_code == 0, res.output
    log = d / "run" / "log-0000.mcap"
    b = bytearray(log.read_bytes())
    for i in range(len(b) // 2, len(b) // 2 + 64):
        b[i] ^= 0xFF
    log.write_bytes(bytes(b))
    return d / "run"


@pytest.mark.parametrize("cmd", [["plot"], ["replay"], ["replay", "--json"]])
def test_a_damaged_log_is_reported_by_every_reader(damaged, cmd):
    res = invoke(cmd[0], damaged, *cmd[1:])
    assert res.exit_code == 0, res.output
    err = flat(res.stderr)
    assert "warning:" in err and "log-0000.mcap" in err and "recovered" in err, err
    assert "Traceback" not in res.output


def test_steps_table_marks_the_row_of_the_summarys_collision_time():
    import json

    doc = json.loads(invoke("plan", "-d", "--steps", "--json").stdout)
    assert doc["collision_steps"]  # fig1 at b = (1,1,1) collides at t = 15
    starred = [row["t"] for row in doc["steps_table"] if row["collision"]]
    assert starred == doc["collision_steps"]
    for row in doc["steps_table"]:  # row t: the move r_{t-1} -> r_t
        assert row["position"] == doc["trajectory"][row["t"] - 1] and row["reached"] == doc["trajectory"][row["t"]]
    text = invoke("plan", "-d", "--steps").stdout
    assert any(line.strip().startswith(f"{doc['collision_steps'][0]}*") for line in text.splitlines())


@pytest.mark.parametrize("step", [0.3, 0.05])
def test_the_slow_loop_note_is_true_and_in_the_worlds_terms(tmp_path, step):
    f = tmp_path / "odd.yaml"
    f.write_text(
        f"arena: {{width: 10, height: 10}}\nstart: [2, 5]\ngoal: [8, 5]\ncandidates: {{v_max: 0.6, step: {step}}}\n"
        "max_steps: 30\n"
    )
    res = invoke("evaluate", f, "-n", 5)
    note = flat(res.stderr)
    assert res.exit_code == 0, res.output
    assert f"step {step:g}" in note and "power-of-two" in note and "NumPy reference loop" in note
    assert "lattice s*Z" not in note and "reference_chunk" not in note and "learn." not in note


def test_bench_times_a_world_learn_accepts(tmp_path):
    f = tmp_path / "odd.yaml"
    f.write_text(
        "arena: {width: 10, height: 10}\nstart: [2, 5]\ngoal: [8, 5]\ncandidates: {v_max: 1, step: 0.3}\nmax_steps: 30\n"
    )
    res = invoke("bench", f, "-n", 5, "-r", 1, "--pipeline", 5, "--json")
    assert res.exit_code == 0, res.output
    assert "NumPy reference loop" in flat(res.stderr)


def test_diverging_weights_are_recognised():
    from pathplan_cli.learn.health import diverging

    b0 = [1.0, 1.0, 1.0]
    assert diverging(b0, b0, [1.001, 0.999, 1.0]) is None
    assert "epsilon" in diverging(b0, b0, [1e10, 1.0, 1.0])
    assert "epsilon" in diverging(b0, [2.0, 2.0, 2.0], [-5.0, 9.0, 2.0])
    assert "finite" in diverging(b0, b0, [np.nan, 1.0, 1.0])
