"""The chunks of one MCAP log file, damage-tolerant, on the ``mcap`` library.

A finished file is read through its summary: every chunk its index lists is
read at its offset, decompressed and CRC-checked by mcap
(``get_chunk_data_stream(chunk, validate_crc=True)``); a damaged chunk is
skipped and counted, the others are kept. A file without a usable summary (a
killed writer) is streamed with ``StreamReader`` from the start up to its last
complete chunk.
"""

from __future__ import annotations

import os
import struct
from collections.abc import Iterator
from dataclasses import dataclass, field
from io import BytesIO
from pathlib import Path
from typing import BinaryIO

from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, Footer, Metadata
from mcap.stream_reader import StreamReader, get_chunk_data_stream

from pathplan_cli.runlog.files import TOPIC_EPISODE


@dataclass
class Scan:
    """What one pass over a file found."""

    path: Path
    indexed: bool = False
    """The file's summary (index) was read: chunks were located through it."""
    complete: bool = False
    """The file ends with a footer (its writer finished)."""
    config: dict | None = None
    metadata: dict | None = None
    progress: list[dict] = field(default_factory=list)
    error: str | None = None
    """Why the pass stopped early (streaming) or the first damaged chunk (indexed)."""
    damaged_chunks: int = 0
    bad_messages: int = 0
    expected: int | None = None
    """``/episode`` count according to the index."""

    def damaged(self, err: BaseException, where: str = "") -> None:
        self.damaged_chunks += 1
        self.error = self.error or f"{where}{why(err)}"


_PLAIN = {
    "EndOfFile": "the file ends inside a record (cut short)",
    "CRCValidationError": "its CRC does not match (the bytes changed after writing)",
    "RecordLengthLimitExceeded": "a record claims an impossible length (damaged bytes)",
    "InvalidMagic": "it does not start or end like an MCAP file",
    "ZstdError": "its compressed bytes do not decompress",
    "LZ4FrameError": "its compressed bytes do not decompress",
    "DecodeError": "a message does not decode",
}


def why(err: BaseException) -> str:
    """A damage in plain words, the library's own text after it where it has one."""
    name = err.__class__.__name__
    text = str(err).strip()
    plain = _PLAIN.get(name)
    if plain is None:
        return f"{name}: {text}" if text else name
    return f"{plain}; {text}" if text else plain


def _summary(fh: BinaryIO):
    """The file's summary through mcap's indexed reader, or None (no footer, damaged index)."""
    try:
        reader = make_reader(fh)
        summ = reader.get_summary()
        if summ is None or not summ.chunk_indexes:
            return None, None
        return reader, summ
    except Exception:  # noqa: BLE001 - a file without a usable index: stream it instead
        return None, None


def chunks(fh: BinaryIO, scan: Scan, channels: dict[int, str], use_index: bool = True) -> Iterator[Chunk]:
    """Chunk records of a file, located by its index when it has one, else by streaming
    from the start; stops (streaming) or skips (indexed) at damage, noting it in ``scan``.
    ``channels`` (id -> topic) is filled from the summary or from the records met."""
    reader, summ = _summary(fh) if use_index else (None, None)
    if summ is not None:
        scan.indexed = scan.complete = True
        channels.update({c.id: c.topic for c in summ.channels.values()})
        ep_ids = [c.id for c in summ.channels.values() if c.topic == TOPIC_EPISODE]
        if summ.statistics is not None:
            scan.expected = sum(summ.statistics.channel_message_counts.get(i, 0) for i in ep_ids)
        try:
            for md in reader.iter_metadata():
                if md.name == "pathplan" and scan.metadata is None:
                    scan.metadata = dict(md.metadata)
        except Exception:  # noqa: BLE001 - metadata is a fallback only
            pass
        for ci in sorted(summ.chunk_indexes, key=lambda c: c.chunk_start_offset):
            try:
                fh.seek(ci.chunk_start_offset)
                head = fh.read(9)  # opcode (1) + record length (8)
                if len(head) < 9 or head[0] != Opcode.CHUNK:
                    raise McapError(f"no chunk record at offset {ci.chunk_start_offset}")
                yield Chunk.read(ReadDataStream(fh))
            except Exception as err:  # noqa: BLE001 - skip this chunk, keep the others
                scan.damaged(err, f"chunk at byte {ci.chunk_start_offset}: ")
        return
    fh.seek(0)
    size = os.fstat(fh.fileno()).st_size
    try:
        for rec in StreamReader(fh, emit_chunks=True, record_size_limit=max(size, 1 << 16)).records:
            if isinstance(rec, Chunk):
                yield rec
            elif isinstance(rec, Channel):
                channels[rec.id] = rec.topic
            elif isinstance(rec, Metadata) and rec.name == "pathplan" and scan.metadata is None:
                scan.metadata = dict(rec.metadata)
            elif isinstance(rec, Footer):
                scan.complete = True
    except GeneratorExit:
        raise
    except Exception as err:  # noqa: BLE001 - truncated or corrupt: keep what was whole
        scan.error = why(err)


def messages(chunk: Chunk, channels: dict[int, str]) -> list[tuple[str, int, bytes]]:
    """``(topic, log_time, data)`` of every Message record in a chunk; Channel records met are
    added to ``channels``. mcap decompresses the chunk and checks its CRC (raises on damage);
    the records are walked here with ``struct``, no Python object per record: 4.3-4.8 s
    instead of 6.7-7.2 s of CPU with ``breakup_chunk`` for a log of 10^6 episodes."""
    stream, size = get_chunk_data_stream(chunk, validate_crc=True)
    if size != chunk.uncompressed_size:
        raise McapError(f"chunk decompressed to {size} bytes, expected {chunk.uncompressed_size}")
    data = stream.read(size)
    unpack = struct.unpack_from
    out = []
    o = 0
    while o + 9 <= size:
        op = data[o]
        (ln,) = unpack("<Q", data, o + 1)
        b = o + 9
        o = b + ln
        if o > size:
            raise McapError("record runs past the end of its chunk")
        if op == Opcode.MESSAGE:
            ch, _seq, t = unpack("<HIQ", data, b)
            topic = channels.get(ch)
            if topic is not None:
                out.append((topic, t, data[b + 22 : o]))
        elif op == Opcode.CHANNEL:
            rec = Channel.read(ReadDataStream(BytesIO(data[b:o])))
            channels[rec.id] = rec.topic
    return out
