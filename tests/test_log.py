"""The MCAP run log: encoder vs protobuf reference, round trip through learning,
resume/dedup, flush, errors, and a SIGKILLed writer (damaged files: test_runlog_damage.py)."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from pathplan_cli.config import Experiment, World, parse
from pathplan_cli.core.objective import Scene
from pathplan_cli.core.records import EpisodeBatch
from pathplan_cli.errors import PathplanError
from pathplan_cli.learn import reinforce as learn
from pathplan_cli.runlog import NS_PER_EPISODE, RunLog, log_files, read_log, schema

ROOT = Path(__file__).resolve().parents[1]

SMALL_WORLD = {
    "name": "small",
    "arena": {"width": 60, "height": 40},
    "start": [10, 20],
    "goal": [50, 20],
    "goal_radius": 2,
    "candidates": {"v_max": 5, "step": 1},
    "max_steps": 40,
    "obstacles": [
        {"type": "rectangle", "min": [25, 8], "max": [32, 26]},
        {"type": "circle", "center": [42, 30], "radius": 4},
        {"type": "polygon", "vertices": [[36, 10], [46, 12], [38, 14]]},
    ],
}


def small_world() -> World:
    return parse(World, SMALL_WORLD, "test")


def experiment(seed: int = 0, episodes: int = 30) -> Experiment:
    return parse(Experiment, {"learning": {"seed": seed, "episodes": episodes}}, "test")


def synthetic_batch(n: int, start: int, max_steps: int = 30, seed: int = 0) -> EpisodeBatch:
    """Random but valid-looking rows: lattice walks, some timeouts, some collisions, a 0-step episode."""
    rng = np.random.default_rng(seed + start)
    b = EpisodeBatch.empty(n, max_steps)
    b.n = n
    b.index[:] = np.arange(start, start + n)
    b.steps[:] = rng.integers(1, max_steps + 1, n)
    b.steps[0] = 0
    v = rng.integers(-5, 6, (n, max_steps, 2)).astype(float)
    b.velocities[:] = v
    b.positions[:, 0] = (10.5, 20.25)
    b.positions[:, 1:] = b.positions[:, :1] + np.cumsum(v, axis=1)
    b.collided[:] = rng.random((n, max_steps)) < 0.05
    b.arrived[:] = rng.random(n) < 0.7
    b.min_clearance[:] = rng.random(n) * 15
    b.R[:], b.R_time[:], b.R_dist[:] = rng.random((3, n)) * 10
    b.b_before[:] = 1 + rng.normal(0, 0.01, (n, 3))
    b.b_after[:] = b.b_before + rng.normal(0, 1e-4, (n, 3))
    b.eligibility[:] = rng.normal(0, 3, (n, 3))
    return b


def write_synthetic(run_dir: Path, batches: list[EpisodeBatch], **kw) -> None:
    world = small_world()
    with RunLog(run_dir, world, experiment(), **kw) as log:
        for b in batches:
            log.write(b)


# ------------------------------------------------------------------------ encoder
def test_fast_encoder_decodes_to_the_protobuf_reference_and_batch_values():
    b = synthetic_batch(200, 5_000_000)
    b.collided[3, b.steps[3] :] = True  # padding past N must not count as collisions
    fast = schema.encode_batch(b)
    differ = 0
    for i in range(b.n):
        ref = schema.encode_reference(b, i)
        m_fast, m_ref = schema.EpisodeMessage(), schema.EpisodeMessage()
        m_fast.ParseFromString(fast[i])
        m_ref.ParseFromString(ref)
        assert m_fast == m_ref
        assert m_fast.SerializeToString() == ref  # the same message, canonically encoded
        differ += fast[i] != ref
        n = int(b.steps[i])
        assert m_fast.index == b.index[i] and m_fast.steps == n
        assert list(zip(m_fast.x, m_fast.y)) == [tuple(p) for p in b.positions[i, : n + 1].tolist()]
        assert list(m_fast.collision_steps) == (np.flatnonzero(b.collided[i, :n]) + 1).tolist()
        assert m_fast.n_collisions == len(m_fast.collision_steps)
        assert m_fast.arrival_time == (n if b.arrived[i] else -1)
        assert [m_fast.b_after.goal, m_fast.b_after.smth, m_fast.b_after.clsn] == b.b_after[i].tolist()
    assert differ  # zero scalars are written by encode_batch, left out by protobuf


def test_schema_is_a_self_contained_file_descriptor_set():
    from google.protobuf import descriptor_pb2

    fds = descriptor_pb2.FileDescriptorSet.FromString(schema.file_descriptor_set())
    assert [f.name for f in fds.file] == ["pathplan/episode.proto"]
    names = [m.name for m in fds.file[0].message_type]
    assert names == ["Terms", "Episode"] and fds.file[0].package == "pathplan"


# --------------------------------------------------------------------- round trip
def test_round_trip_through_learning(tmp_path):
    world, exp = small_world(), experiment(seed=3)
    scene = Scene.build(world, exp)
    state = learn.LearnerState.start(exp)
    captured: list[EpisodeBatch] = []
    with RunLog(tmp_path, world, exp, path_every=10) as log:

        def sink(batch, st):
            captured.append(batch.copy())
            log.write(batch)

        learn.run(scene, exp, state, 30, chunk=10, on_chunk=sink)

    data = read_log(tmp_path)
    assert data.notes == []
    assert data.world == world and data.experiment == exp
    assert len(data) == 30 and data.index.tolist() == list(range(30))
    rows = [(b, i) for b in captured for i in range(b.n)]
    for k, (b, i) in enumerate(rows):
        assert data.episode(k) == b.episode(i)  # every field, exact floats
        assert data.steps[k] == b.steps[i] and data.arrived[k] == b.arrived[i]
        assert data.arrival_time[k] == (b.steps[i] if b.arrived[i] else -1)
        assert data.n_collisions[k] == len(b.collision_steps(i))
        for name in ("min_clearance", "R", "R_time", "R_dist"):
            assert getattr(data, name)[k] == getattr(b, name)[i], name
        for name in ("b_before", "b_after", "eligibility"):
            assert getattr(data, name)[k].tolist() == getattr(b, name)[i].tolist(), name
    assert data.b_after[-1].tolist() == state.b.tolist()
    assert data.wall_duration is not None and data.wall_duration >= 0

    # the file itself, through mcap's indexed reader
    (f,) = log_files(tmp_path)
    with open(f, "rb") as fh:
        reader = make_reader(fh)
        summ = reader.get_summary()
        topics = {c.topic: summ.schemas[c.schema_id] for c in summ.channels.values()}
        counts = {c.topic: summ.statistics.channel_message_counts.get(c.id, 0) for c in summ.channels.values()}
        assert topics["/episode"].name == "pathplan.Episode" and topics["/episode"].encoding == "protobuf"
        assert topics["/world"].name == topics["/path"].name == "foxglove.SceneUpdate"
        assert topics["/config"].encoding == "jsonschema"
        assert counts["/episode"] == 30 and counts["/world"] == 1 and counts["/config"] == 1
        assert counts["/path"] == 4  # episodes 0, 10, 20 and the last one, 29
        assert all(ci.compression == "zstd" for ci in summ.chunk_indexes)
        times = [(m.log_time, s.name) for s, _c, m in reader.iter_messages(topics=["/episode"])]
        assert [t for t, _ in times] == [k * NS_PER_EPISODE for k in range(30)]
        cfg = [json.loads(m.data) for _s, _c, m in reader.iter_messages(topics=["/config"])]
        assert cfg[0]["world"] == world.model_dump(mode="json")
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        assert json.loads(meta["pathplan"]["experiment"]) == exp.model_dump(mode="json")


# ------------------------------------------------------------------ resume, dedup
def test_resume_appends_a_file_and_later_copy_wins(tmp_path):
    write_synthetic(tmp_path, [synthetic_batch(20, 0)])
    second = synthetic_batch(20, 10, seed=99)  # overlaps 10..19 with different values
    write_synthetic(tmp_path, [second], append=True)
    assert [f.name for f in log_files(tmp_path)] == ["log-0000.mcap", "log-0001.mcap"]
    data = read_log(tmp_path)
    assert data.index.tolist() == list(range(30))
    assert data.R[10:].tolist() == second.R[:20].tolist()
    assert data.episode(15) == second.episode(5)
    assert any("more than once" in n for n in data.notes)


def test_gap_is_noted_and_existing_log_needs_append(tmp_path):
    write_synthetic(tmp_path, [synthetic_batch(10, 0), synthetic_batch(10, 15)])
    data = read_log(tmp_path)
    assert len(data) == 20 and any("missing" in n and "10..14" in n for n in data.notes)
    with pytest.raises(PathplanError, match="already holds a log"):
        RunLog(tmp_path, small_world(), experiment())


def test_episodes_per_file_splits_and_reads_as_one(tmp_path):
    write_synthetic(tmp_path, [synthetic_batch(25, 0), synthetic_batch(25, 25)], episodes_per_file=20)
    assert len(log_files(tmp_path)) == 3
    data = read_log(tmp_path)
    assert data.index.tolist() == list(range(50)) and data.notes == []
    assert data.episode(45)["index"] == 45


def test_no_log_and_missing_episode_raise_pathplan_error(tmp_path):
    with pytest.raises(PathplanError, match="no log"):
        read_log(tmp_path)
    with pytest.raises(PathplanError, match="no such run directory"):
        read_log(tmp_path / "absent")
    write_synthetic(tmp_path / "r", [synthetic_batch(5, 0)])
    with pytest.raises(PathplanError, match="episode 7 is not in the log"):
        read_log(tmp_path / "r").episode(7)


# ---------------------------------------------------------------------- SIGKILL
CHILD = textwrap.dedent(
    """
    import sys, time
    sys.path.insert(0, {tests!r})
    from test_log import small_world, experiment, synthetic_batch
    from pathplan_cli.runlog import RunLog
    log = RunLog({run!r}, small_world(), experiment(), flush_every=100)
    k = 0
    while True:
        log.write(synthetic_batch(100, k * 100))
        k += 1
        print(k, flush=True)
        time.sleep(0.02)
    """
)


@pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="POSIX only")
def test_sigkilled_writer_leaves_a_readable_log(tmp_path):
    run = tmp_path / "run"
    code = CHILD.format(tests=str(ROOT / "tests"), run=str(run))
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True, env=env)
    try:
        deadline = time.time() + 20
        written = 0
        while written < 10 and time.time() < deadline:
            line = p.stdout.readline()
            if not line:
                break
            written = int(line)
        time.sleep(0.1)
        p.send_signal(signal.SIGKILL)
        p.wait(5)
    finally:
        if p.poll() is None:
            p.kill()
    assert written >= 10, "the writer process did not get going"
    log = read_log(run)
    n = len(log)
    assert n % 100 == 0 and 500 <= n, n  # whole flushed batches only
    assert log.index.tolist() == list(range(n))
    assert any("incomplete" in note for note in log.notes)
    shutil.rmtree(run)


def test_flush_puts_every_written_episode_on_disk(tmp_path):
    world = small_world()
    with RunLog(tmp_path, world, experiment(), flush_every=10_000) as log:
        log.write(synthetic_batch(37, 0))
        log.flush(fsync=True)
        # the file is still open and has no index, yet holds all 37 episodes
        snapshot = tmp_path / "snap"
        snapshot.mkdir()
        shutil.copy(log_files(tmp_path)[0], snapshot / "log-0000.mcap")
        log.write(synthetic_batch(5, 37))
    part = read_log(snapshot)
    assert part.index.tolist() == list(range(37)) and any("incomplete" in n for n in part.notes)
    assert read_log(tmp_path).index.tolist() == list(range(42))


def test_writer_thread_error_reaches_the_caller(tmp_path, monkeypatch):
    import pathplan_cli.runlog.writer as writer

    def boom(*_args):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(writer.schema, "encode_batch", boom)
    log = RunLog(tmp_path, small_world(), experiment())
    log.write(synthetic_batch(5, 0))
    with pytest.raises(PathplanError, match="writing the log failed.*No space left"):
        log.close()
