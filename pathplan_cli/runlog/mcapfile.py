"""An MCAP file written a batch of messages at a time (the layout of the ``mcap`` library's Writer).

``mcap.writer.Writer.add_message`` costs ~6 us of Python per message (a ``Message`` and its
record builder, an index tuple, the statistics), more than the whole budget of an episode.
Here every record is one of ``mcap.records``' classes written by the library, except the two
made by the thousand: the ``Message`` records of a chunk (a 31-byte NumPy head before each
message) and its ``MessageIndex`` records (one NumPy array of ``(log_time, offset)``). The
file has what mcap's Writer writes: schemas and channels (in the data section and repeated in
the summary), zstd chunks with CRCs, message indexes, chunk and metadata indexes, statistics
and summary offsets, so mcap's readers and Foxglove open it as they open any other.
"""

from __future__ import annotations

import struct
import zlib
from collections import defaultdict
from typing import BinaryIO

import lz4.frame
import numpy as np
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)
from mcap.writer import MCAP0_MAGIC

MESSAGE_HEAD = np.dtype(
    [("op", "u1"), ("length", "<u8"), ("channel", "<u2"), ("sequence", "<u4"), ("log_time", "<u8"), ("publish", "<u8")]
)
"""A ``Message`` record up to its data: opcode, record length, channel id, sequence, log and publish time."""
ZSTD_LEVEL = 1
"""zstd level of the chunks (mcap's Writer uses 3: ~1 % smaller files for ~40 % more compression time)."""


class McapFile:
    """One MCAP file on ``stream`` (binary, seekable position): register schemas and channels,
    ``add_messages`` in bulk, ``flush`` (close the chunk and hand it to the OS), ``finish``.

    compression: ``zstd``, ``lz4`` or ``none``; a chunk is closed when it reaches ``chunk_size``
    bytes (uncompressed) or on ``flush``."""

    def __init__(self, stream: BinaryIO, library: str, chunk_size: int = 1 << 20, compression: str = "zstd"):
        self.stream, self.chunk_size = stream, chunk_size
        self.compression = "" if compression == "none" else compression
        self._zstd = zstandard.ZstdCompressor(level=ZSTD_LEVEL)
        self.schemas: list[Schema] = []
        self.channels: list[Channel] = []
        self.chunk_indexes: list[ChunkIndex] = []
        self.metadata_indexes: list[MetadataIndex] = []
        self.counts: dict[int, int] = defaultdict(int)
        self.time_range: tuple[int, int] | None = None
        self._parts: list[bytes] = []
        self._size = 0
        self._index: dict[int, list[tuple[np.ndarray, np.ndarray]]] = defaultdict(list)
        self._chunk_range: tuple[int, int] | None = None
        stream.write(MCAP0_MAGIC)
        self._record(Header(profile="", library=library))

    def _record(self, record) -> int:
        """Write one record at the end of the data section; returns its offset."""
        rb = RecordBuilder()
        record.write(rb)
        offset = self.stream.tell()
        self.stream.write(rb.end())
        return offset

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        self.schemas.append(Schema(id=len(self.schemas) + 1, name=name, encoding=encoding, data=data))
        self._record(self.schemas[-1])
        return self.schemas[-1].id

    def register_channel(self, topic: str, message_encoding: str, schema_id: int) -> int:
        ch = Channel(id=len(self.channels) + 1, topic=topic, message_encoding=message_encoding, schema_id=schema_id,
                     metadata={})  # fmt: skip
        self.channels.append(ch)
        self._record(ch)
        return ch.id

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        offset = self._record(Metadata(name=name, metadata=data))
        self.metadata_indexes.append(MetadataIndex(offset=offset, length=self.stream.tell() - offset, name=name))

    def add_message(self, channel: int, log_time: int, data: bytes, sequence: int = 0) -> None:
        self.add_messages(channel, np.array([log_time], np.uint64), [data], np.array([sequence], np.uint32))

    def add_messages(self, channel: int, log_times: np.ndarray, datas: list[bytes], sequences: np.ndarray) -> None:
        """Messages on ``channel`` (publish time = log time), in this order, into the open chunk;
        a chunk that reaches ``chunk_size`` is closed and the rest goes into the next."""
        n = len(datas)
        lens = np.fromiter(map(len, datas), np.int64, n) + MESSAGE_HEAD.itemsize
        head = np.zeros(n, MESSAGE_HEAD)
        head["op"], head["channel"] = Opcode.MESSAGE, channel
        head["length"] = lens - 9
        head["sequence"], head["log_time"] = sequences, log_times
        head["publish"] = log_times
        hb, H = head.tobytes(), MESSAGE_HEAD.itemsize
        i = 0
        while i < n:
            ends = np.cumsum(lens[i:])
            j = i + min(int(np.searchsorted(ends, self.chunk_size - self._size)) + 1, n - i)
            parts: list[bytes] = [b""] * (2 * (j - i))
            parts[0::2] = [hb[k * H : (k + 1) * H] for k in range(i, j)]
            parts[1::2] = datas[i:j]
            self._parts.append(b"".join(parts))
            t = log_times[i:j]
            self._index[channel].append((t, self._size + ends[: j - i] - lens[i:j]))
            self._size += int(ends[j - i - 1])
            lo, hi = int(t.min()), int(t.max())
            r = self._chunk_range
            self._chunk_range = (lo, hi) if r is None else (min(r[0], lo), max(r[1], hi))
            self.counts[channel] += j - i
            if self._size >= self.chunk_size:
                self.close_chunk()
            i = j

    def close_chunk(self) -> None:
        """Write the open chunk (compressed, with its CRC) and its message indexes."""
        if not self._parts:
            return
        data = b"".join(self._parts)
        if self.compression == "zstd":
            packed = self._zstd.compress(data)
        elif self.compression == "lz4":
            packed = lz4.frame.compress(data)
        else:
            packed = data
        lo, hi = self._chunk_range
        chunk = Chunk(compression=self.compression, data=packed, message_start_time=lo, message_end_time=hi,
                      uncompressed_crc=zlib.crc32(data), uncompressed_size=len(data))  # fmt: skip
        start = self._record(chunk)
        index_start = self.stream.tell()
        offsets = {}
        for ch, pieces in self._index.items():
            entries = np.empty((sum(len(t) for t, _ in pieces), 2), "<u8")
            entries[:, 0] = np.concatenate([t for t, _ in pieces])
            entries[:, 1] = np.concatenate([o for _, o in pieces])
            offsets[ch] = self.stream.tell()
            self.stream.write(struct.pack("<BQHI", Opcode.MESSAGE_INDEX, 6 + entries.nbytes, ch, entries.nbytes))
            self.stream.write(entries.tobytes())
        self.chunk_indexes.append(
            ChunkIndex(
                message_start_time=lo,
                message_end_time=hi,
                chunk_start_offset=start,
                chunk_length=index_start - start,
                message_index_offsets=offsets,
                message_index_length=self.stream.tell() - index_start,
                compression=self.compression,
                compressed_size=len(packed),
                uncompressed_size=len(data),
            )  # fmt: skip
        )
        r = self.time_range
        self.time_range = (lo, hi) if r is None else (min(r[0], lo), max(r[1], hi))
        self._parts, self._size, self._chunk_range = [], 0, None
        self._index.clear()

    def flush(self) -> None:
        """Close the open chunk and hand the file's bytes to the OS (they survive a killed process)."""
        self.close_chunk()
        self.stream.flush()

    def finish(self) -> None:
        """The last chunk, the data end and the summary (what mcap's ``Writer.finish`` writes)."""
        self.close_chunk()
        self._record(DataEnd(data_section_crc=0))
        summary_start = self.stream.tell()
        lo, hi = self.time_range or (0, 0)
        stats = Statistics(message_count=sum(self.counts.values()), schema_count=len(self.schemas),
                           channel_count=len(self.channels), attachment_count=0,
                           metadata_count=len(self.metadata_indexes), chunk_count=len(self.chunk_indexes),
                           message_start_time=lo, message_end_time=hi,
                           channel_message_counts=dict(self.counts))  # fmt: skip
        rb = RecordBuilder()
        offsets = []
        for opcode, records in (
            (Opcode.SCHEMA, self.schemas),
            (Opcode.CHANNEL, self.channels),
            (Opcode.STATISTICS, [stats]),
            (Opcode.CHUNK_INDEX, self.chunk_indexes),
            (Opcode.METADATA_INDEX, self.metadata_indexes),
        ):
            start = rb.count
            for rec in records:
                rec.write(rb)
            offsets.append(SummaryOffset(group_opcode=opcode, group_start=summary_start + start,
                                         group_length=rb.count - start))  # fmt: skip
        offset_start = summary_start + rb.count
        for off in offsets:
            off.write(rb)
        summary = rb.end()
        crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start, offset_start), zlib.crc32(summary))
        self.stream.write(summary)
        self._record(Footer(summary_start=summary_start, summary_offset_start=offset_start, summary_crc=crc))
        self.stream.write(MCAP0_MAGIC)
