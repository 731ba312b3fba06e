"""Damaged logs: files cut at arbitrary bytes, a chunk that no longer decompresses, a chunk
whose bytes decompress but fail their CRC, and garbage; with the index and without."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from test_log import synthetic_batch, write_synthetic

from pathplan_cli.errors import PathplanError
from pathplan_cli.runlog import log_files, read_log


# -------------------------------------------------------------------- truncation
def _chunk_ends(path: Path) -> list[tuple[int, int]]:
    """(end offset of each chunk record, /episode messages in it), from the intact file's
    index, each chunk read by itself with mcap's record classes."""
    from mcap.data_stream import ReadDataStream
    from mcap.records import Chunk, Message
    from mcap.stream_reader import breakup_chunk

    with open(path, "rb") as fh:
        summ = make_reader(fh).get_summary()
        ep_ids = {c.id for c in summ.channels.values() if c.topic == "/episode"}
        out = []
        for ci in summ.chunk_indexes:
            fh.seek(ci.chunk_start_offset + 9)  # opcode (1) + record length (8)
            chunk = Chunk.read(ReadDataStream(fh))
            n = sum(isinstance(r, Message) and r.channel_id in ep_ids for r in breakup_chunk(chunk))
            out.append((ci.chunk_start_offset + ci.chunk_length, n))
        return out


def test_log_cut_at_arbitrary_bytes_reads_up_to_last_whole_chunk(tmp_path):
    full = tmp_path / "full"
    # 100-episode batches, flushed every 100 episodes: chunks of distinct time ranges
    batches = [synthetic_batch(100, k * 100) for k in range(6)]
    write_synthetic(full, batches, flush_every=100)
    (src,) = log_files(full)
    data = src.read_bytes()
    ends = _chunk_ends(src)
    assert len(ends) >= 6
    rng = np.random.default_rng(1)
    cuts = sorted(
        {
            0,
            5,
            8,
            40,
            300,
            ends[0][0] - 1,
            ends[0][0],
            ends[0][0] + 9,
            ends[2][0] + 3,
            len(data) - 1,
            len(data) - 30,
            *rng.integers(1, len(data), 8).tolist(),
        }
    )
    seen: set[int] = set()
    for cut in cuts:
        d = tmp_path / f"cut{cut}"
        d.mkdir()
        (d / "log-0000.mcap").write_bytes(data[:cut])
        # episodes in chunks that end before the cut (chunks overlapping in time share counting)
        expected = sum(n for end, n in ends if end <= cut)
        try:
            log = read_log(d)
        except PathplanError as err:  # only before the metadata that names the world
            assert expected == 0 and "nothing recoverable" in str(err), (cut, err)
            continue
        assert len(log) == expected, cut
        seen.add(expected)
        assert log.index.tolist() == list(range(expected))
        if expected:  # a full episode from a file without an index
            k = int(rng.integers(0, expected))
            assert log.episode(k) == batches[k // 100].episode(k % 100)
        assert any("log-0000.mcap" in n and f"recovered {expected} episodes" in n for n in log.notes), log.notes
    assert {0, 100, 600} <= seen and len(seen) >= 4  # the cuts hit several chunk counts


def test_corrupt_chunk_is_skipped_with_an_index_and_ends_the_stream_without(tmp_path):
    write_synthetic(tmp_path / "a", [synthetic_batch(100, k * 100) for k in range(4)], flush_every=100)
    (src,) = log_files(tmp_path / "a")
    ends = _chunk_ends(src)
    assert [n for _, n in ends[:4]] == [100, 100, 100, 100]
    buf = bytearray(src.read_bytes())
    mid = (ends[1][0] + ends[2][0]) // 2  # inside the third chunk's compressed data
    buf[mid : mid + 16] = b"\xff" * 16
    for name, data in (("indexed", bytes(buf)), ("no_footer", bytes(buf[: ends[3][0] + 10]))):
        d = tmp_path / name
        d.mkdir()
        (d / "log-0000.mcap").write_bytes(data)
        log = read_log(d)
        if name == "indexed":  # the index locates the chunks after the damaged one
            assert log.index.tolist() == [*range(200), *range(300, 400)]
            assert any("1 damaged chunk(s) skipped" in n for n in log.notes)
            assert any("100 episodes missing" in n and "200..299" in n for n in log.notes)
        else:  # streaming cannot trust what follows
            assert log.index.tolist() == list(range(200))
            assert any("recovered 200 episodes" in n for n in log.notes)


def test_garbage_file_raises_pathplan_error(tmp_path):
    (tmp_path / "log-0000.mcap").write_bytes(b"not an mcap file at all" * 10)
    with pytest.raises(PathplanError, match="nothing recoverable"):
        read_log(tmp_path)


def test_chunk_failing_its_crc_is_skipped_and_named(tmp_path):
    """Uncompressed chunks: one byte of episode 150's R is changed, the record lengths are not,
    so the chunk still parses; only its CRC tells. The reader must drop that chunk only."""
    src_dir = tmp_path / "src"
    write_synthetic(src_dir, [synthetic_batch(100, k * 100) for k in range(4)], flush_every=100, compression="none")
    (src,) = log_files(src_dir)
    buf = bytearray(src.read_bytes())
    ends = _chunk_ends(src)
    assert [n for _, n in ends[:4]] == [100, 100, 100, 100]
    at = buf.find(b"\x09" + struct.pack("<Q", 150))  # tag of field 1 (fixed64), then the index
    assert ends[0][0] < at < ends[1][0]  # inside the second chunk
    r_at = at + 22  # R: after index, steps, arrived and arrival_time with their tags
    assert struct.unpack_from("<d", buf, r_at)[0] == synthetic_batch(100, 100).R[50]
    buf[r_at + 7] ^= 0x40  # still a finite double, a different one
    for name, data in (("indexed", bytes(buf)), ("no_footer", bytes(buf[: ends[3][0] + 10]))):
        d = tmp_path / name
        d.mkdir()
        (d / "log-0000.mcap").write_bytes(data)
        log = read_log(d)
        if name == "indexed":
            assert log.index.tolist() == [*range(100), *range(200, 400)]
            assert any(
                n.startswith("log-0000.mcap: 1 damaged chunk(s) skipped") and "crc" in n.lower() for n in log.notes
            ), log.notes
        else:  # streaming stops at the damaged chunk
            assert log.index.tolist() == list(range(100))
            assert any("log-0000.mcap" in n and "recovered 100 episodes" in n for n in log.notes), log.notes
        assert synthetic_batch(100, 100).R[50] not in log.R.tolist()


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
def test_every_compression_reads_back(tmp_path, compression):
    batches = [synthetic_batch(100, 0), synthetic_batch(50, 100)]
    write_synthetic(tmp_path, batches, flush_every=60, compression=compression)
    with open(log_files(tmp_path)[0], "rb") as fh:
        summ = make_reader(fh).get_summary()
    assert {ci.compression for ci in summ.chunk_indexes} == {"" if compression == "none" else compression}
    log = read_log(tmp_path)
    assert log.notes == [] and log.index.tolist() == list(range(150))
    assert log.R.tolist() == [*batches[0].R.tolist(), *batches[1].R.tolist()]
    assert np.isfinite(log.min_clearance).all()
