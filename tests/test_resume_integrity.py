"""A resume continues the run it started, or refuses (exit 2) with every file left as it was:
edited inputs, damaged checkpoints, damaged run directories; resume output covers the whole run."""

import json
import random
import re
import shutil

import pytest
from runs_helpers import invoke, make_run, refused, snapshot, weights


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    """A run of 2,000 episodes; the tests resume it to 4,000 (``MORE``)."""
    return make_run(tmp_path_factory.mktemp("resume"), 2000)


MORE = ("-n", 4000, "-q", "--no-plots")


@pytest.fixture
def run(base, tmp_path):
    d = tmp_path / "copy"
    shutil.copytree(base, d)
    return d


def test_the_base_run_resumes(run):
    res = invoke("learn", "--resume", run, *MORE)
    assert res.exit_code == 0, res.output
    assert "resuming" in res.output and "at episode 2,000 of 4,000" in res.output
    assert weights(run)["episodes"] == 4000


@pytest.mark.parametrize(
    "name, old, new, field",
    [
        ("world.yaml", "radius: 3.0", "radius: 4.0", "goal_radius"),
        ("world.yaml", "- 28.0", "- 29.0", "obstacles[0].vertices[0][0]"),
        ("experiment.yaml", "epsilon: 1.0e-05", "epsilon: 0.001", "learning.epsilon"),
        ("experiment.yaml", "seed: 0", "seed: 1", "learning.seed"),
    ],
)
def test_an_edited_input_is_refused_naming_file_and_field(run, name, old, new, field):
    path = run / name
    text = path.read_text()
    assert old in text, text
    path.write_text(text.replace(old, new, 1))
    before = snapshot(run)
    refused(invoke("learn", "--resume", run, *MORE), str(path), "changed", field)
    assert snapshot(run) == before


def test_a_comment_added_to_an_input_is_not_a_change(run):
    (run / "world.yaml").write_text("# a note\n" + (run / "world.yaml").read_text())
    assert invoke("learn", "--resume", run, *MORE).exit_code == 0


def test_episodes_may_change_and_are_recorded(run):
    res = invoke("learn", "--resume", run, "-n", 3000, "-q", "--no-plots")
    assert res.exit_code == 0, res.output
    ck = json.loads((run / "checkpoint.json").read_text())
    assert ck["episode"] == 3000 and ck["inputs"]["experiment.yaml"]["doc"]["learning"]["episodes"] == 3000
    assert invoke("learn", "--resume", run, "-q").exit_code == 0  # the record matches the file


def test_a_finished_run_says_so(run):
    assert invoke("learn", "--resume", run, *MORE).exit_code == 0
    before = snapshot(run)
    res = invoke("learn", "--resume", run, "-q")
    assert res.exit_code == 0 and f"{run} is finished: 4,000 of 4,000 episodes" in res.output
    assert "nan" not in res.output and "0 of 0" not in res.output
    assert snapshot(run) == before


def test_totals_after_a_resume_cover_the_whole_run(run, tmp_path):
    before = weights(run)
    res = invoke("learn", "--resume", run, *MORE)
    after = weights(run)
    assert after["wall_seconds"] > before["wall_seconds"]
    assert after["collision_episodes"] >= before["collision_episodes"]
    assert "of 4,000" in res.output and "resumed at 2,000" in res.output
    assert "first 10k" not in res.output  # the window is named by its real size


def test_a_short_run_names_its_real_first_window(tmp_path):
    world = tmp_path / "w.yaml"
    from runs_helpers import SMALL

    world.write_text(SMALL)
    res = invoke("learn", world, "-n", 1000, "-o", tmp_path / "r", "-q", "--no-plots")
    assert "first 1,000 episodes" in res.output and "10k" not in res.output


# ------------------------------------------------------------------ fuzzing the checkpoint
def _mutations(ck: dict, rnd: random.Random) -> list[tuple[str, object]]:
    """(label, new checkpoint text or object) pairs."""
    out: list[tuple[str, object]] = []
    for k in list(ck):
        d = dict(ck)
        del d[k]
        out.append((f"delete {k}", d))
        for bad in (None, "x", [], {}, True, float("nan"), float("inf"), -1, 10**30):
            d = dict(ck)
            d[k] = bad
            out.append((f"{k}={bad!r}", d))
    for ep in (-7, -1, 1, 10**9, 4001, 1.5, "2000"):
        out.append((f"episode={ep!r}", {**ck, "episode": ep}))
    for v in (float("nan"), float("inf"), 1e308 * 10, "1"):
        out.append((f"b[1]={v!r}", {**ck, "b": [ck["b"][0], v, ck["b"][2]]}))
        out.append((f"grad[0]={v!r}", {**ck, "grad": [v, 0.0, 0.0]}))
    out.append(("grad of 2", {**ck, "grad": [0.0, 0.0]}))
    rng = ck["rng"]
    for label, r in [
        ("MT19937", {**rng, "bit_generator": "MT19937"}),
        ("even inc", {**rng, "state": {**rng["state"], "inc": 2}}),
        ("state str", {**rng, "state": {**rng["state"], "state": "12"}}),
        ("no state", {k: v for k, v in rng.items() if k != "state"}),
        ("has_uint32 7", {**rng, "has_uint32": 7}),
        ("uinteger -1", {**rng, "uinteger": -1}),
    ]:
        out.append((f"rng {label}", {**ck, "rng": r}))
    tot = ck["totals"]
    for label, t in [
        ("collisions > episodes", {**tot, "collision_episodes": 10**6}),
        ("wall -1", {**tot, "wall_seconds": -1.0}),
        ("no initial", {k: v for k, v in tot.items() if k != "initial"}),
    ]:
        out.append((f"totals {label}", {**ck, "totals": t}))
    out.append(("inputs lost", {**ck, "inputs": {"world.yaml": ck["inputs"]["world.yaml"]}}))
    text = json.dumps(ck)
    for cut in sorted(rnd.sample(range(1, len(text)), 5)):
        out.append((f"truncated at {cut}", text[:cut]))
    out += [("empty", ""), ("a list", "[]"), ("binary", "\x00\xff")]
    return out


def test_fuzzed_checkpoints_are_refused_cleanly_and_never_rewritten(base, tmp_path):
    ck = json.loads((base / "checkpoint.json").read_text())
    cases = _mutations(ck, random.Random(0))
    assert len(cases) > 80
    for i, (label, doc) in enumerate(cases):
        run = tmp_path / f"c{i}"
        shutil.copytree(base, run)
        text = doc if isinstance(doc, str) else json.dumps(doc)
        (run / "checkpoint.json").write_text(text)
        before = snapshot(run)
        res = invoke("learn", "--resume", run, "-q", "--no-plots", "-n", 2000)
        assert res.exit_code in (0, 2), (label, res.exit_code, res.output)
        assert "Traceback" not in res.output and "internal error" not in res.output, (label, res.output)
        if res.exit_code == 2:
            assert "checkpoint.json" in res.output, (label, res.output)
            assert snapshot(run) == before, label
        shutil.rmtree(run)


@pytest.mark.parametrize(
    "damage",
    ["no world", "no experiment", "no weights", "no checkpoint", "world is a dir", "bad yaml", "extra log", "no logs"],
)
def test_a_damaged_run_directory_is_exit_0_or_2(base, tmp_path, damage):
    run = tmp_path / "r"
    shutil.copytree(base, run)
    name = {"no world": "world.yaml", "no experiment": "experiment.yaml", "no weights": "weights.json"}
    if damage in name:
        (run / name[damage]).unlink()
    elif damage == "no checkpoint":
        (run / "checkpoint.json").unlink()
    elif damage == "world is a dir":
        (run / "world.yaml").unlink()
        (run / "world.yaml").mkdir()
    elif damage == "bad yaml":
        (run / "experiment.yaml").write_text("learning: [unclosed\n")
    elif damage == "extra log":
        (run / "log-0007.mcap").write_bytes(b"\x89MCAP0\r\n garbage")
    elif damage == "no logs":
        for p in run.glob("log-*.mcap"):
            p.unlink()
    before = snapshot(run)
    res = invoke("learn", "--resume", run, *MORE)
    assert res.exit_code in (0, 2), (res.exit_code, res.output)
    assert "Traceback" not in res.output and "internal error" not in res.output, res.output
    if res.exit_code == 2:
        assert snapshot(run) == before


def test_after_kill_9_weights_json_agrees_with_the_checkpoint(tmp_path):
    import subprocess
    import sys
    import time

    from runs_helpers import SMALL

    world = tmp_path / "w.yaml"
    world.write_text(SMALL)
    run = tmp_path / "k"
    cmd = [sys.executable, "-m", "pathplan_cli", "learn", str(world), "-n", "2000000", "-o", str(run), "-q"]
    proc = subprocess.Popen([*cmd, "--checkpoint-every", "2000"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        deadline = time.time() + 120
        while time.time() < deadline:
            ck = (run / "checkpoint.json").read_text() if (run / "checkpoint.json").exists() else "{}"
            if json.loads(ck).get("episode", 0) >= 6000:
                break
            time.sleep(0.05)
    finally:
        proc.kill()
        proc.wait(30)
    from pathplan_cli.runs.rundir import load_weights

    ck = json.loads((run / "checkpoint.json").read_text())
    w = load_weights(run)  # the file itself may be one checkpoint behind, for the microseconds between renames
    assert ck["episode"] >= 6000
    assert (w["episodes"], w["final"]) == (ck["episode"], ck["b"])
    assert w["collision_episodes"] == ck["totals"]["collision_episodes"]


def test_b_and_grad_of_different_lengths_are_refused(run):
    """3 weights and a gradient of 4 are each valid alone (a team has 3 to 5), but not together."""
    path = run / "checkpoint.json"
    ck = json.loads(path.read_text())
    assert len(ck["b"]) == 3
    path.write_text(json.dumps({**ck, "grad": [0.0, 0.0, 0.0, 0.0]}))
    before = snapshot(run)
    refused(invoke("learn", "--resume", run, *MORE), str(path), "'b' and 'grad'")
    assert snapshot(run) == before


def test_a_resume_refuses_a_log_that_lacks_episodes_the_checkpoint_counts(run):
    (run / "log-0000.mcap").write_bytes(b"")  # the checkpoint is at 2,000
    before = snapshot(run)
    refused(invoke("learn", "--resume", run, *MORE), "log-0000.mcap", "2,000")
    assert snapshot(run) == before


def test_a_resume_refuses_a_truncated_log(run):
    log = run / "log-0000.mcap"
    log.write_bytes(log.read_bytes()[: log.stat().st_size // 3])
    before = snapshot(run)
    refused(invoke("learn", "--resume", run, *MORE), "log-0000.mcap", "missing from the log", "..1999")
    assert snapshot(run) == before


def test_a_resume_refuses_the_log_of_another_run(run, tmp_path):
    other = make_run(tmp_path, 2000, "other", "--seed", 7)  # the same world, another seed
    shutil.copy(other / "log-0000.mcap", run / "log-0000.mcap")
    before = snapshot(run)
    refused(invoke("learn", "--resume", run, *MORE), str(run / "log-0000.mcap"), "another run", "learning.seed")
    assert snapshot(run) == before


def test_replay_reports_episodes_missing_at_the_start_and_the_end(run):
    res = invoke("learn", "--resume", run, *MORE)  # log-0001.mcap holds 2,000..3,999
    assert res.exit_code == 0, res.output
    (run / "log-0000.mcap").write_bytes(b"")
    text = " ".join(invoke("replay", run).output.split())
    assert "2,000 episodes missing from the log: 0..1999" in text, text
    log = run / "log-0001.mcap"
    log.write_bytes(log.read_bytes()[: log.stat().st_size // 2])  # its last chunks lost; the checkpoint is at 4,000
    text = " ".join(invoke("replay", run).output.split())
    m = re.search(
        r"([\d,]+) episodes missing from the log: 0\.\.1999, (\d+)\.\.3999 \(the checkpoint counts 4,000\)", text
    )
    assert m is not None, text
    assert int(m.group(1).replace(",", "")) == 2000 + 4000 - int(m.group(2))
