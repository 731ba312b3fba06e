"""The chunks of one MCAP log file, damage-tolerant, on the ``mcap`` library.

A finished file is read through its summary: every chunk its index lists is
read at its offset, decompressed and CRC-checked by mcap
(``get_chunk_data_stream(chunk, validate_crc=True)``); a damaged chunk is
skipped and counted, the others are kept. A file without a usable summary (a
killed writer) is streamed with ``StreamReader`` from the start up to its last
complete chunk. Within a chunk, messages are located by the chunk's message
indexes as NumPy arrays (:func:`messages`), no Python object per message.
"""

from __future__ import annotations

import os
import struct
from collections.abc import Iterator
from dataclasses import dataclass, field
from io import BytesIO
from pathlib import Path
from typing import BinaryIO

import numpy as np
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, Footer, MessageIndex, Metadata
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


@dataclass
class Messages:
    """The messages of one chunk by topic: message ``k`` of a topic is ``data[starts[k]:ends[k]]``,
    logged at ``times[k]``, in file order."""

    data: bytes
    by_topic: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]

    def of(self, topic: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        empty = np.zeros(0, np.int64)
        return self.by_topic.get(topic, (empty, empty, empty))

    def datas(self, topic: str) -> list[bytes]:
        starts, ends, _ = self.of(topic)
        return [self.data[a:b] for a, b in zip(starts.tolist(), ends.tolist())]


Index = dict[int, np.ndarray]
"""A chunk's message indexes: channel id -> ``(m, 2)`` entries ``(log_time, offset)``."""


def _indexes(raw: bytes) -> Index:
    """The ``MessageIndex`` records in ``raw`` (those that follow a chunk): their entries as one
    array each, not a tuple per message as ``mcap.records.MessageIndex.read`` makes them."""
    out, o = {}, 0
    while o + 15 <= len(raw) and raw[o] == Opcode.MESSAGE_INDEX:
        ln, ch, size = struct.unpack_from("<QHI", raw, o + 1)
        if size % 16 or o + 15 + size > len(raw) or ln != 6 + size:
            raise McapError("a message index record is malformed")
        out[ch] = np.frombuffer(raw, "<u8", size // 8, o + 15).reshape(-1, 2)
        o += 9 + ln
    return out


def _stream_index(index: MessageIndex) -> np.ndarray:
    return np.array(index.records, np.uint64).reshape(-1, 2)


def chunks(fh: BinaryIO, scan: Scan, channels: dict[int, str], use_index: bool = True) -> Iterator[tuple[Chunk, Index]]:
    """Chunk records of a file with their message indexes (empty where the file has none),
    located by its index when it has one, else by streaming from the start; stops (streaming)
    or skips (indexed) at damage, noting it in ``scan``. ``channels`` (id -> topic) is filled
    from the summary or from the records met."""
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
                chunk = Chunk.read(ReadDataStream(fh))
            except Exception as err:  # noqa: BLE001 - skip this chunk, keep the others
                scan.damaged(err, f"chunk at byte {ci.chunk_start_offset}: ")
                continue
            try:
                fh.seek(ci.chunk_start_offset + ci.chunk_length)
                index = _indexes(fh.read(ci.message_index_length))
            except Exception:  # noqa: BLE001 - the chunk is still read, record by record
                index = {}
            yield chunk, index
        return
    fh.seek(0)
    size = os.fstat(fh.fileno()).st_size
    pending: tuple[Chunk, Index] | None = None
    try:
        for rec in StreamReader(fh, emit_chunks=True, record_size_limit=max(size, 1 << 16)).records:
            if isinstance(rec, MessageIndex) and pending is not None:
                pending[1][rec.channel_id] = _stream_index(rec)
                continue
            if pending is not None:
                yield pending
                pending = None
            if isinstance(rec, Chunk):
                pending = (rec, {})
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
    if pending is not None:
        yield pending


_HEAD = struct.Struct("<BQHIQ")  # a Message record up to its log time: opcode, length, channel, sequence


def messages(chunk: Chunk, channels: dict[int, str], index: Index | None = None) -> Messages:
    """The messages of a chunk by topic; Channel records met inside it are added to ``channels``.
    mcap decompresses the chunk and checks its CRC (raises on damage). The chunk's message
    indexes locate its messages as arrays (checked against the records they point at); a chunk
    without them, or with channels declared inside it, is walked record by record."""
    stream, size = get_chunk_data_stream(chunk, validate_crc=True)
    if size != chunk.uncompressed_size:
        raise McapError(f"chunk decompressed to {size} bytes, expected {chunk.uncompressed_size}")
    data = stream.read(size)
    if index and all(ch in channels for ch in index):
        found = _located(data, channels, index)
        if found is not None:
            return Messages(data, found)
    return Messages(data, _walk(data, channels))


def _located(data: bytes, channels: dict[int, str], index: Index) -> dict | None:
    """Messages through the message indexes, or None if an entry does not point at a Message
    record of its channel and time (then the chunk is walked)."""
    buf = np.frombuffer(data, np.uint8)
    found = {}
    for ch, entries in index.items():
        times, offs = entries[:, 0], entries[:, 1].astype(np.int64)
        order = np.argsort(offs, kind="stable")
        times, offs = times[order], offs[order]
        if len(offs) and (offs.min() < 0 or offs.max() + _HEAD.size + 8 > len(buf)):
            return None
        head = buf[offs[:, None] + np.arange(_HEAD.size)].view(
            np.dtype([("op", "u1"), ("length", "<u8"), ("channel", "<u2"), ("seq", "<u4"), ("time", "<u8")])
        )[:, 0]
        ends = offs + 9 + head["length"].astype(np.int64)
        if not ((head["op"] == Opcode.MESSAGE) & (head["channel"] == ch) & (head["time"] == times)).all():
            return None
        if len(offs) and (ends.max() > len(buf) or (head["length"] < 22).any()):
            return None
        topic = channels[ch]
        prev = found.get(topic)
        starts = offs + 9 + 22
        found[topic] = (starts, ends, times.astype(np.int64)) if prev is None else _merge(prev, (starts, ends, times))
    return found


def _merge(a, b):
    """Two channels of one topic, in file order."""
    starts, ends, times = (np.concatenate([x, y]) for x, y in zip(a, b))
    order = np.argsort(starts, kind="stable")
    return starts[order], ends[order], times[order].astype(np.int64)


def _walk(data: bytes, channels: dict[int, str]) -> dict:
    """Messages by walking every record of the chunk (a chunk without usable message indexes)."""
    size = len(data)
    unpack = struct.unpack_from
    lists: dict[str, tuple[list, list, list]] = {}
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
                starts, ends, times = lists.setdefault(topic, ([], [], []))
                starts.append(b + 22)
                ends.append(o)
                times.append(t)
        elif op == Opcode.CHANNEL:
            rec = Channel.read(ReadDataStream(BytesIO(data[b:o])))
            channels[rec.id] = rec.topic
    return {topic: tuple(np.array(x, np.int64) for x in v) for topic, v in lists.items()}
