"""MCAP records written in bulk: messages packed into chunks with numpy (no Python step per message), and the
summary section (schemas, channels, statistics, indexes, summary offsets, footer) built from what was written.

`RecordWriter` is the one MCAP writer of the project: `write_mcap` starts it on an empty file, and the annotated
copy starts it after the input's data section, copied as it is, carrying the input's summary records forward.
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass, field
from typing import BinaryIO

import numpy as np
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.records import (
    Attachment,
    AttachmentIndex,
    Channel,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    McapRecord,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)

MAGIC = b"\x89MCAP0\r\n"
OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK, OP_MESSAGE_INDEX = 0x03, 0x04, 0x05, 0x06, 0x07
OP_CHUNK_INDEX, OP_ATTACHMENT_INDEX, OP_STATISTICS, OP_METADATA_INDEX = 0x08, 0x0A, 0x0B, 0x0D
OP_FOOTER = 0x02
MESSAGE_HEAD = np.dtype([("op", "u1"), ("length", "<u8"), ("channel", "<u2"), ("sequence", "<u4"),
                         ("log_time", "<u8"), ("publish_time", "<u8")])  # packed: 31 bytes
CHUNK_BYTES = 1 << 20
SUMMARY_GROUPS = (OP_SCHEMA, OP_CHANNEL, OP_STATISTICS, OP_CHUNK_INDEX, OP_ATTACHMENT_INDEX, OP_METADATA_INDEX)


def record_bytes(record: McapRecord) -> bytes:
    """One record, framed (opcode, length, body), as the mcap library serialises it."""
    b = RecordBuilder()
    record.write(b)
    return b.end()


@dataclass(frozen=True)
class Payloads:
    """Message payloads as one buffer and the start and length of each payload in it."""

    blob: bytes
    starts: np.ndarray
    lengths: np.ndarray

    @staticmethod
    def of(items: list[bytes]) -> Payloads:
        lengths = np.fromiter((len(p) for p in items), dtype=np.int64, count=len(items))
        return Payloads(b"".join(items), np.cumsum(lengths) - lengths, lengths)

    @staticmethod
    def from_lines(text: bytes) -> Payloads:
        """One payload per newline-terminated line (what polars' `write_ndjson` produces)."""
        ends = np.flatnonzero(np.frombuffer(text, dtype=np.uint8) == 10)
        starts = np.concatenate([[0], ends[:-1] + 1]).astype(np.int64)
        return Payloads(text, starts, ends - starts)

    def __len__(self) -> int:
        return len(self.starts)

    def take(self, idx: np.ndarray) -> Payloads:
        """The payloads `idx`, in that order (the buffer shared)."""
        return Payloads(self.blob, self.starts[idx], self.lengths[idx])


def concat_payloads(parts: list[Payloads]) -> Payloads:
    shift = np.cumsum([0] + [len(p.blob) for p in parts[:-1]])
    starts = np.concatenate([p.starts + s for p, s in zip(parts, shift, strict=True)])
    return Payloads(b"".join(p.blob for p in parts), starts, np.concatenate([p.lengths for p in parts]))


def pack_messages(channel: np.ndarray, sequence: np.ndarray, log_time: np.ndarray, publish_time: np.ndarray,
                  payloads: Payloads, take: np.ndarray) -> tuple[bytes, np.ndarray]:
    """The Message records of messages `take` (in that order) as one buffer, and each record's offset in it."""
    n = len(take)
    lengths = payloads.lengths[take]
    size = 31 + lengths
    offsets = np.cumsum(size) - size
    head = np.empty(n, dtype=MESSAGE_HEAD)
    head["op"], head["length"] = OP_MESSAGE, 22 + lengths
    head["channel"], head["sequence"] = channel[take], sequence[take]
    head["log_time"], head["publish_time"] = log_time[take], publish_time[take]
    out = np.empty(int(size.sum()), dtype=np.uint8)
    out[(offsets[:, None] + np.arange(31)).ravel()] = head.view(np.uint8)
    total = int(lengths.sum())
    if total:
        src = np.frombuffer(payloads.blob, dtype=np.uint8)
        shift = np.repeat(payloads.starts[take] - offsets - 31, lengths)
        dest = np.arange(total, dtype=np.int64) + np.repeat(offsets + 31 - (np.cumsum(lengths) - lengths), lengths)
        out[dest] = src[dest + shift]
    return out.tobytes(), offsets


def message_indexes(channel: np.ndarray, log_time: np.ndarray, offsets: np.ndarray) -> list[tuple[int, bytes]]:
    """One MessageIndex record per channel of a chunk: (channel id, record)."""
    out = []
    for ch in np.unique(channel).tolist():
        sel = channel == ch
        pairs = np.empty((int(sel.sum()), 2), dtype="<u8")
        pairs[:, 0], pairs[:, 1] = log_time[sel], offsets[sel]
        body = struct.pack("<HI", ch, pairs.nbytes) + pairs.tobytes()
        out.append((ch, struct.pack("<BQ", OP_MESSAGE_INDEX, len(body)) + body))
    return out


@dataclass
class RecordWriter:
    """Writes the records of an MCAP file in order, tracking the data section's CRC and the summary parts.

    `summary` holds raw summary records by opcode (those of a copied input are carried as they are: their
    offsets still hold); `stats` is the running Statistics."""

    fh: BinaryIO
    pos: int = 0
    crc: int = 0
    summary: dict[int, list[bytes]] = field(default_factory=lambda: {op: [] for op in SUMMARY_GROUPS})
    stats: Statistics = field(default_factory=lambda: Statistics(0, 0, {}, 0, 0, 0, 0, 0, 0))
    next_schema: int = 1
    next_channel: int = 1

    def raw(self, data: bytes | memoryview) -> int:
        """Write bytes of the data section; returns where they start."""
        at = self.pos
        self.fh.write(data)
        self.crc = zlib.crc32(data, self.crc)
        self.pos += len(data)
        return at

    def start(self, profile: str, library: str) -> None:
        self.raw(MAGIC)
        self.raw(record_bytes(Header(profile=profile, library=library)))

    def declare(self, op: int, rec: bytes, record_id: int) -> None:
        """A framed Schema or Channel record (`op`) into the data section and the summary, counted; the ids this
        writer hands out next come after `record_id`."""
        self.raw(rec)
        self.summary[op].append(rec)
        if op == OP_SCHEMA:
            self.stats.schema_count += 1
            self.next_schema = max(self.next_schema, record_id + 1)
        else:
            self.stats.channel_count += 1
            self.next_channel = max(self.next_channel, record_id + 1)

    def add_schema(self, name: str, encoding: str, data: bytes) -> int:
        sid = self.next_schema
        self.declare(OP_SCHEMA, record_bytes(Schema(id=sid, name=name, encoding=encoding, data=data)), sid)
        return sid

    def add_channel(self, topic: str, message_encoding: str, schema_id: int, metadata: dict[str, str]) -> int:
        cid = self.next_channel
        self.declare(OP_CHANNEL, record_bytes(Channel(id=cid, topic=topic, message_encoding=message_encoding,
                                                      schema_id=schema_id, metadata=dict(metadata))), cid)
        return cid

    def add_messages(self, channel: np.ndarray, sequence: np.ndarray, log_time: np.ndarray,
                     publish_time: np.ndarray, payloads: Payloads, chunk_bytes: int = CHUNK_BYTES) -> None:
        """Messages in the order given, zstd-chunked about `chunk_bytes` of records per chunk."""
        n = len(channel)
        if n == 0:
            return
        channel, sequence = np.asarray(channel, np.uint16), np.asarray(sequence, np.uint32)
        log_time, publish_time = np.asarray(log_time, np.uint64), np.asarray(publish_time, np.uint64)
        ends = np.cumsum(31 + payloads.lengths)
        cuts = np.searchsorted(ends, np.arange(chunk_bytes, int(ends[-1]), chunk_bytes))
        bounds = np.unique(np.concatenate([[0], cuts, [n]]))
        zstd = zstandard.ZstdCompressor()
        for a, b in zip(bounds[:-1].tolist(), bounds[1:].tolist(), strict=True):
            take = np.arange(a, b)
            records, offsets = pack_messages(channel, sequence, log_time, publish_time, payloads, take)
            packed = zstd.compress(records)
            t = log_time[take]
            body = struct.pack("<QQQII", int(t.min()), int(t.max()), len(records), zlib.crc32(records), 4) + \
                b"zstd" + struct.pack("<Q", len(packed))
            self.add_chunk([struct.pack("<BQ", OP_CHUNK, len(body) + len(packed)) + body, packed],
                           int(t.min()), int(t.max()), "zstd", len(packed), len(records), channel[take], t, offsets)

    def add_chunk(self, parts: list[bytes], start_time: int, end_time: int, compression: str, compressed_size: int,
                  uncompressed_size: int, channel: np.ndarray, log_time: np.ndarray, offsets: np.ndarray) -> None:
        """A framed Chunk record (in parts), then a MessageIndex per channel from the messages it holds
        (channel, log time and offset in its records each), counted in the chunk index and the statistics."""
        start = self.pos
        for part in parts:
            self.raw(part)
        index_start, index_offsets = self.pos, {}
        for ch, rec in message_indexes(channel, log_time, offsets):
            index_offsets[ch] = self.raw(rec)
        self.summary[OP_CHUNK_INDEX].append(record_bytes(ChunkIndex(
            message_start_time=start_time, message_end_time=end_time, chunk_start_offset=start,
            chunk_length=index_start - start, message_index_offsets=index_offsets,
            message_index_length=self.pos - index_start, compression=compression, compressed_size=compressed_size,
            uncompressed_size=uncompressed_size)))
        st = self.stats
        had = st.message_count > 0
        st.chunk_count += 1
        st.message_count += len(channel)
        for ch, count in zip(*np.unique(channel, return_counts=True), strict=True):
            st.channel_message_counts[int(ch)] = st.channel_message_counts.get(int(ch), 0) + int(count)
        if len(channel):
            lo, hi = int(log_time.min()), int(log_time.max())
            st.message_start_time = min(st.message_start_time, lo) if had else lo
            st.message_end_time = max(st.message_end_time, hi)

    def add_attachment(self, name: str, media_type: str, data: bytes, log_time: int, create_time: int) -> None:
        rec = record_bytes(Attachment(create_time=create_time, log_time=log_time, name=name, media_type=media_type,
                                      data=data))
        at = self.raw(rec)
        self.summary[OP_ATTACHMENT_INDEX].append(record_bytes(AttachmentIndex(
            offset=at, length=len(rec), create_time=create_time, log_time=log_time, data_size=len(data), name=name,
            media_type=media_type)))
        self.stats.attachment_count += 1

    def add_metadata(self, name: str, metadata: dict[str, str]) -> None:
        rec = record_bytes(Metadata(name=name, metadata=dict(metadata)))
        at = self.raw(rec)
        self.summary[OP_METADATA_INDEX].append(record_bytes(MetadataIndex(offset=at, length=len(rec), name=name)))
        self.stats.metadata_count += 1

    def finish(self) -> None:
        """Data end, the summary section grouped by opcode with its offsets, the footer and the closing magic."""
        self.raw(record_bytes(DataEnd(data_section_crc=self.crc)))
        summary_start = self.pos
        self.summary[OP_STATISTICS] = [record_bytes(self.stats)]
        parts, offsets, at = [], [], summary_start
        for op in SUMMARY_GROUPS:
            group = b"".join(self.summary[op])
            if group:
                parts.append(group)
                offsets.append(record_bytes(SummaryOffset(group_opcode=op, group_start=at, group_length=len(group))))
                at += len(group)
        summary = b"".join(parts) + b"".join(offsets)
        footer_head = struct.pack("<BQQQ", OP_FOOTER, 20, summary_start, at)
        crc = zlib.crc32(footer_head, zlib.crc32(summary))
        self.fh.write(summary)
        self.fh.write(record_bytes(Footer(summary_start=summary_start, summary_offset_start=at, summary_crc=crc)))
        self.fh.write(MAGIC)
