"""`learn`, `--resume`, interruption, `evaluate --from`, `replay`, `bench` on tiny budgets."""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from pathplan_cli.cli.app import app
from pathplan_cli.runlog import read_log

runner = CliRunner()

SMALL = """
name: small
arena: {width: 60, height: 40}
start: [8, 20]
goal: [52, 20]
goal_radius: 3
candidates: {v_max: 4, step: 1}
max_steps: 40
obstacles:
  - {type: polygon, vertices: [[28, 14], [34, 21], [27, 24]]}
"""


@pytest.fixture
def world(tmp_path) -> Path:
    f = tmp_path / "small.yaml"
    f.write_text(SMALL)
    return f


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args])


def learn(world, out, n, *extra):
    res = invoke("learn", world, "--episodes", n, "--out", out, "--quiet", "--no-plots", *extra)
    assert res.exit_code == 0, res.output
    return json.loads((out / "weights.json").read_text())


def test_learn_writes_a_complete_run_directory(world, tmp_path):
    out = tmp_path / "run"
    res = invoke("learn", world, "--episodes", 3000, "--out", out, "--quiet")
    assert res.exit_code == 0, res.output
    for name in ("world.yaml", "experiment.yaml", "checkpoint.json", "weights.json", "fig3_reward.png"):
        assert (out / name).is_file(), name
    weights = json.loads((out / "weights.json").read_text())
    assert weights["episodes"] == 3000 and weights["initial"] == [1.0, 1.0, 1.0]
    log = read_log(out)
    assert len(log) == 3000 and not log.notes
    np.testing.assert_array_equal(log.index, np.arange(3000))
    assert log.b_after[-1].tolist() == weights["final"]  # the log ends where the weights do
    np.testing.assert_array_equal(log.b_before[1:], log.b_after[:-1])  # online rule: one update per episode


def test_same_seed_same_weights_and_resume_is_bit_for_bit(world, tmp_path):
    whole = learn(world, tmp_path / "a", 4000)
    again = learn(world, tmp_path / "b", 4000)
    assert whole["final"] == again["final"]
    learn(world, tmp_path / "c", 1500)
    res = invoke("learn", "--resume", tmp_path / "c", "--episodes", 4000, "--quiet", "--no-plots")
    assert res.exit_code == 0, res.output
    resumed = json.loads((tmp_path / "c" / "weights.json").read_text())
    assert resumed["final"] == whole["final"] and resumed["episodes"] == 4000
    log = read_log(tmp_path / "c")
    assert len(log.files) == 2 and len(log) == 4000
    other = learn(world, tmp_path / "d", 4000, "--seed", 1)
    assert other["final"] != whole["final"]


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_stop_signal_stops_cleanly_and_resume_matches_an_uninterrupted_run(world, tmp_path, sig):
    out = tmp_path / "int"
    cmd = [
        sys.executable,
        "-m",
        "pathplan_cli",
        "learn",
        str(world),
        "-n",
        "1000000",
        "--out",
        str(out),
        "-q",
        "--no-plots",
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.time() + 120
    while not (out / "log-0000.mcap").exists() and time.time() < deadline:
        time.sleep(0.02)
    time.sleep(0.5)  # the loop is running now
    proc.send_signal(sig)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr.decode()
    done = json.loads((out / "weights.json").read_text())["episodes"]
    assert 0 < done < 1_000_000, "the run should have been stopped part-way"
    assert len(read_log(out)) == done  # nothing the checkpoint counts is missing from the log
    target = done + 2000
    res = invoke("learn", "--resume", out, "--episodes", target, "--quiet", "--no-plots")
    assert res.exit_code == 0, res.output
    full = learn(world, tmp_path / "full", target)
    assert json.loads((out / "weights.json").read_text())["final"] == full["final"]
    assert len(read_log(out)) == target


def test_sigkill_before_the_first_checkpoint_can_be_resumed(world, tmp_path):
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "pathplan_cli", "learn", str(world), "-n", "1000000", "--out", str(out), "-q"]
    proc = subprocess.Popen(cmd + ["--checkpoint-every", "10000000"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.time() + 120
    while not (out / "log-0000.mcap").exists() and time.time() < deadline:
        time.sleep(0.02)
    time.sleep(0.7)
    proc.kill()
    proc.wait(timeout=30)
    assert json.loads((out / "checkpoint.json").read_text())["episode"] == 0
    logged = len(read_log(out))  # what the killed writer had flushed, recovered without an index
    target = logged + 2000
    res = invoke("learn", "--resume", out, "--episodes", target, "--quiet", "--no-plots")
    assert res.exit_code == 0, res.output
    full = learn(world, tmp_path / "full", target)
    assert json.loads((out / "weights.json").read_text())["final"] == full["final"]
    log = read_log(out)
    assert len(log) == target
    np.testing.assert_array_equal(log.b_after[-1], full["final"])


def test_a_negative_b3_is_reported(tmp_path):
    # On the bundled fig1 a robot attracted by D_clsn reaches a wall: R = 0, the run is dead.
    res = invoke("learn", "-n", 1000, "--weights", "1,1,-0.01", "--out", tmp_path / "neg", "-q", "--no-plots")
    assert res.exit_code == 0, res.output
    assert "b3 = -0.01" in res.stderr and "D_clsn now attracts" in res.stderr  # as it happens
    assert json.loads((tmp_path / "neg" / "weights.json").read_text())["final"] == [1.0, 1.0, -0.01]  # dead: R = 0


def test_the_log_decodes_from_its_own_schemas_alone(world, tmp_path):
    """What Foxglove does: decode every message with the schema stored in the file."""
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    learn(world, tmp_path / "r", 1500, "--path-every", 500)
    log = read_log(tmp_path / "r")
    seen: dict[str, list] = {}
    with open(tmp_path / "r" / "log-0000.mcap", "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for schema, channel, message in reader.iter_messages():
            if schema.encoding == "protobuf":
                seen.setdefault(channel.topic, []).append(
                    DecoderFactory().decoder_for("protobuf", schema)(message.data)
                )
            else:
                seen.setdefault(channel.topic, []).append(json.loads(message.data))
    episodes = seen["/episode"]
    assert [e.index for e in episodes] == list(range(1500))
    assert [e.R for e in episodes] == log.R.tolist()
    assert [e.b_after.clsn for e in episodes] == log.b_after[:, 2].tolist()
    e7 = log.episode(7)
    assert list(zip(episodes[7].x, episodes[7].y, strict=True)) == [tuple(p) for p in e7["trajectory"]]
    (world_msg,) = seen["/world"]
    assert {"walls", "start", "goal", "obstacle/0"} <= {ent.id for ent in world_msg.entities}
    paths = seen["/path"]
    assert len(paths) == 4  # episodes 0, 500, 1000 and the last
    assert len(paths[1].entities[0].lines[0].points) == log.steps[500] + 1
    assert seen["/config"][0]["world"]["name"] == "small"


def test_a_world_the_kernel_cannot_tabulate_learns_on_the_reference_loop(tmp_path):
    f = tmp_path / "odd.yaml"
    f.write_text(
        "arena: {width: 10, height: 10}\nstart: [2, 5]\ngoal: [8, 5]\ncandidates: {v_max: 1, step: 0.3}\nmax_steps: 30\n"
    )
    res = invoke("learn", f, "-n", 20, "--out", tmp_path / "odd", "-q", "--no-plots")
    assert res.exit_code == 0, res.output
    assert "NumPy reference loop" in res.stderr
    assert len(read_log(tmp_path / "odd")) == 20
    res = invoke("evaluate", f, "--episodes", 5, "--json")
    assert res.exit_code == 0 and "NumPy reference loop" in res.stderr
    assert json.loads(res.stdout)["stochastic"]["episodes"] == 5


def test_evaluate_from_a_run_shows_initial_and_learned(world, tmp_path):
    learn(world, tmp_path / "r", 2000)
    res = invoke("evaluate", "--from", tmp_path / "r", "--episodes", 500, "--json")
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert doc["initial"]["weights"] == [1.0, 1.0, 1.0]
    assert doc["learned"]["weights"] == json.loads((tmp_path / "r" / "weights.json").read_text())["final"]
    for side in ("initial", "learned"):
        st = doc[side]["stochastic"]
        assert st["episodes"] == 500
        assert 0 <= st["collision_rate"] <= 1 and 0 <= st["arrival_rate"] <= 1
        assert st["R"]["mean"] == pytest.approx(0.5 * st["R_time"]["mean"] + 0.5 * st["R_dist"]["mean"])
    assert invoke("evaluate", "--from", tmp_path / "r", "--episodes", 100).exit_code == 0


def test_replay_reads_back_one_episode_and_exports(world, tmp_path):
    learn(world, tmp_path / "r", 1000)
    csv = tmp_path / "e.csv"
    res = invoke("replay", tmp_path / "r", "--episode", 7, "--export-csv", csv, "--json")
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert doc["summary"]["episodes"] == 1000
    ep = doc["episode"]
    assert ep["index"] == 7 and len(ep["trajectory"]) == len(ep["velocities"]) + 1
    assert len(csv.read_text().splitlines()) == 1001
    res = invoke("replay", tmp_path / "r", "--episode", 7)
    assert res.exit_code == 0, res.output
    assert "episode 7" in res.stdout and "R = c1 R_time + c2 R_dist" in res.stdout  # the table `plan` prints
    assert invoke("replay", tmp_path / "r", "--episode", 5000).exit_code == 2
    assert invoke("replay", tmp_path / "nothing").exit_code == 2


def test_bench_reports_its_numbers(world):
    res = invoke("bench", world, "--episodes", 200, "--repeats", 2, "--pipeline", 2000, "--json")
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert doc["loop"]["ns_per_candidate_step"] > 0 and doc["loop"]["K"] == 49
    assert doc["pipeline"]["episodes"] == 2000 and doc["pipeline"]["projected_s_1e6"] > 0


def test_a_learning_rate_that_makes_the_weights_diverge_is_warned_about(world, tmp_path):
    exp = tmp_path / "fast.yaml"
    exp.write_text("learning: {epsilon: 1000.0}\n")
    res = invoke("learn", world, "-e", exp, "--episodes", 2000, "--out", tmp_path / "run", "--quiet", "--no-plots")
    assert res.exit_code == 0, res.output
    assert "warning" in res.output and "epsilon" in res.output, res.output
