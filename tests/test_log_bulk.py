"""The bulk log path: a team's batch through the one encoder, files written a chunk at a time that
mcap reads as its own, chunks located by their message indexes (and walked when those are wrong),
and logs of the previous format (mcap's Writer, a team's messages in protobuf's own encoding)."""

from __future__ import annotations

import json
import struct

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import Writer
from test_log import synthetic_batch, write_synthetic

from pathplan_cli.config import load_experiment, load_world
from pathplan_cli.core.team import TeamScene
from pathplan_cli.learn.reinforce import LearnerState, reference_chunk, run
from pathplan_cli.runlog import NS_PER_EPISODE, RunLog, chunks, decode, log_files, read_log, schema

TEAMS = [("team_crossing", "team"), ("team_together", "team_together")]  # repulsion; attraction


def team_batch(world: str, exp_name: str, n: int = 16):
    exp = load_experiment(exp_name)
    world_ = load_world(world)
    team = TeamScene.build(world_, exp)
    rows = []
    run(team, exp, LearnerState.start(exp), n, runner=reference_chunk, chunk=n,
        on_chunk=lambda batch, _s: rows.append(batch.copy()))  # fmt: skip
    return world_, exp, team, rows[0]


@pytest.fixture(scope="module", params=TEAMS, ids=[w for w, _ in TEAMS])
def team(request):
    return team_batch(*request.param)


def no_protobuf(monkeypatch):
    def refuse(*_a):
        raise AssertionError("a message went through protobuf")

    monkeypatch.setattr(decode, "_fill_protobuf", refuse)


def test_a_team_batch_encodes_in_bulk_to_the_reference_message(team, monkeypatch):
    _w, _e, scene, b = team
    terms, names = list(scene.term_names), list(scene.names)
    assert b.pair_collided[: b.n].any() and len(terms) == 4  # robot-robot collisions and an interaction term
    fast = schema.encode_batch(b, terms, names)
    for i in range(b.n):
        ref = schema.encode_reference(b, i, terms, names)
        assert decode.parse(fast[i]) == decode.parse(ref)
        assert decode.parse(fast[i]).SerializeToString() == ref  # the same message, canonically encoded
    slow, _ = decode.rows_protobuf(fast, 0)
    no_protobuf(monkeypatch)  # every head is read in bulk, the interaction weights included
    rows, bad = decode.rows_fast(fast, 0)
    assert bad == 0
    for name in decode.SCALARS.names:
        assert np.array_equal(rows[name], slow[name]), name
    k = ("rep", "att").index(terms[3])
    assert np.array_equal(rows["interaction_b_after"][:, k], b.b_after[: b.n, 3])


def test_a_team_log_reads_back_every_robot(team, tmp_path):
    world, exp, scene, b = team
    with RunLog(tmp_path, world, exp, path_every=10) as log:
        log.write(b)
    data = read_log(tmp_path)
    assert np.array_equal(data.R, b.R[: b.n]) and np.array_equal(data.b_after, b.b_after[: b.n, :3])
    ep = data.episode(7)
    assert [r["name"] for r in ep["robots"]] == list(scene.names)
    for r, rob in enumerate(ep["robots"]):
        k = b.robot_steps[7, r]
        assert np.array_equal(rob["trajectory"], b.robot_positions[7, r, : k + 1])
    assert len(ep["collision_pairs"]) == int(b.pair_collided[7, :, : b.steps[7]].sum())


def test_the_file_is_what_mcap_reads(tmp_path):
    """Chunks close at their size (a batch larger than one is split), every message is indexed,
    the summary's CRC and counts hold, as mcap's reader sees them."""
    write_synthetic(tmp_path, [synthetic_batch(3000, 0)], flush_every=10_000, chunk_size=1 << 16, path_every=1000)
    (f,) = log_files(tmp_path)
    with open(f, "rb") as fh:
        reader = make_reader(fh, validate_crcs=True)
        summ = reader.get_summary()
        eps = [m.log_time for _s, c, m in reader.iter_messages() if c.topic == "/episode"]
        assert eps == [k * NS_PER_EPISODE for k in range(3000)]
        assert summ.statistics.message_count == sum(summ.statistics.channel_message_counts.values())
        assert summ.statistics.chunk_count == len(summ.chunk_indexes) > 3000 * 200 // (1 << 16)
        biggest = max(decode.parse(d).ByteSize() for d in schema.encode_batch(synthetic_batch(3000, 0)))
        assert all(ci.uncompressed_size < (1 << 16) + biggest + 100 for ci in summ.chunk_indexes)
        assert [m.log_time for _s, _c, m in reader.iter_messages(topics=["/path"])] == [
            k * NS_PER_EPISODE for k in (0, 1000, 2000, 2999)
        ]


def test_a_clean_log_is_read_through_its_message_indexes(tmp_path, monkeypatch):
    """No chunk of a clean file is walked record by record, indexed or streamed (no footer)."""
    b = synthetic_batch(500, 0)
    write_synthetic(tmp_path / "run", [b], flush_every=100)
    (f,) = log_files(tmp_path / "run")
    cut = tmp_path / "cut"
    cut.mkdir()
    (cut / "log-0000.mcap").write_bytes(f.read_bytes()[: f.stat().st_size - 300])  # no summary

    def refuse(*_a):
        raise AssertionError("a chunk was walked")

    monkeypatch.setattr(chunks, "_walk", refuse)
    for run_dir in (tmp_path / "run", cut):
        data = read_log(run_dir)
        assert data.index.tolist() == list(range(500)), data.notes
        assert np.array_equal(data.eligibility, b.eligibility[:500])


def test_a_message_index_that_points_elsewhere_is_not_trusted(tmp_path):
    """Offsets into a chunk shifted by a record: the chunk is walked, every episode read once."""
    b = synthetic_batch(300, 0)
    write_synthetic(tmp_path, [b], flush_every=100)
    (f,) = log_files(tmp_path)
    raw = bytearray(f.read_bytes())
    with open(f, "rb") as fh:
        summ = make_reader(fh).get_summary()
    ep = next(c.id for c in summ.channels.values() if c.topic == "/episode")
    for ci in summ.chunk_indexes:
        o = ci.message_index_offsets.get(ep)
        if o is None:
            continue
        (size,) = struct.unpack_from("<I", raw, o + 11)
        entries = np.frombuffer(bytes(raw[o + 15 : o + 15 + size]), "<u8").reshape(-1, 2).copy()
        entries[:, 1] = np.roll(entries[:, 1], 1)  # each entry points at its neighbour's record
        raw[o + 15 : o + 15 + size] = entries.tobytes()
    f.write_bytes(bytes(raw))
    data = read_log(tmp_path)
    assert data.index.tolist() == list(range(300)) and data.notes == []
    assert np.array_equal(data.R, b.R[:300])


def test_a_log_of_the_previous_format_still_reads(team, tmp_path):
    """Written by mcap's own Writer (schemas and channels inside the first chunk), a team's
    messages in protobuf's encoding (no fixed-width head): indexed and streamed."""
    world, exp, scene, b = team
    new = tmp_path / "new"
    with RunLog(new, world, exp) as log:
        log.write(b)
    terms, names = list(scene.term_names), list(scene.names)
    old = tmp_path / "old"
    old.mkdir()
    with open(log_files(new)[0], "rb") as fh, open(old / "log-0000.mcap", "wb") as out:
        reader = make_reader(fh)
        w = Writer(out)
        w.start()
        ids = {}
        for s, c, m in reader.iter_messages():
            if c.topic not in ids:
                sid = w.register_schema(s.name, s.encoding, s.data)
                ids[c.topic] = w.register_channel(c.topic, c.message_encoding, sid)
            data = m.data
            if c.topic == "/episode":
                data = schema.encode_reference(b, int(decode.parse(m.data).index), terms, names)
            w.add_message(ids[c.topic], m.log_time, data, m.publish_time)
        md = {x.name: x.metadata for x in reader.iter_metadata()}
        w.add_metadata("pathplan", md["pathplan"])
        w.finish()
    whole = (old / "log-0000.mcap").read_bytes()
    cut = tmp_path / "cut"
    cut.mkdir()
    (cut / "log-0000.mcap").write_bytes(whole[: len(whole) - 200])
    for run_dir in (old, cut):
        data = read_log(run_dir)
        assert data.index.tolist() == list(range(b.n)), data.notes
        k = ("rep", "att").index(terms[3])
        assert np.array_equal(data.interaction_b_after[:, k], b.b_after[: b.n, 3])
        assert np.array_equal(data.R, b.R[: b.n]) and json.dumps(data.episode(3)["robots"])
