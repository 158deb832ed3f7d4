"""Reading MCAP logs into per-topic polars frames, in one sequential pass that also salvages damaged files.

The pass walks the file's records in file order (so time going backwards is visible), decompresses each
chunk once, checks its CRC and decodes payloads in batches per topic. A file that ends early or has a
damaged chunk yields what could be read plus warnings; the summary section, where present, is used to
check that nothing was silently lost.
"""

from __future__ import annotations

import hashlib
import io
import struct
import zlib
from array import array
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import polars as pl
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import (
    Attachment,
    AttachmentIndex,
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Message,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)

from ..errors import LogReadError
from .decoders import DECODERS, Decoded, DecodeError, JsonShapes, decode_json, schema_problem

MAGIC = b"\x89MCAP0\r\n"
OP_SCHEMA, OP_CHANNEL, OP_MESSAGE = 0x03, 0x04, 0x05
BATCH = 65536
INT64_MAX = 2**63 - 1
_HEAD = struct.Struct("<BQ")
_MSG = struct.Struct("<HIQQ")


@dataclass(frozen=True)
class TopicData:
    """Messages of one topic in file order: log times (ns) and decoded fields."""

    topic: str
    schema_name: str
    message_encoding: str
    log_time_ns: np.ndarray
    frame: pl.DataFrame
    left_out: dict[str, str] = field(default_factory=dict)  # fields that could not become columns, and why

    @property
    def count(self) -> int:
        return len(self.log_time_ns)

    def left_out_note(self, path: str) -> str:
        """Why `path` (or the field it lies in) is not among the columns, where it was left out; else ""."""
        for name, why in self.left_out.items():
            if path == name or path.startswith((name + ".", name + "[")):
                return f" (field {name!r} was left out: it {why})"
        return ""


@dataclass(frozen=True)
class SkippedTopic:
    """A topic the reader was not asked for: counted and timed, its messages not decoded."""

    schema_name: str
    message_encoding: str
    count: int
    first_ns: int
    last_ns: int


@dataclass(frozen=True)
class RawLog:
    """Everything read from one log file."""

    path: Path
    topics: dict[str, TopicData]
    metadata: dict[str, dict[str, str]]
    attachments: dict[str, bytes]
    warnings: tuple[str, ...] = ()
    complete: bool = True
    size_bytes: int = 0
    undecodable: dict[str, str] = field(default_factory=dict)  # topics left out, and why
    intact: bool = True  # every chunk read whole, footer and closing magic in place, nothing after them
    sha256: str = ""  # of the whole file, hashed as it was read
    skipped: dict[str, SkippedTopic] = field(default_factory=dict)  # topics not asked for, not decoded

    @property
    def start_ns(self) -> int:
        """The first log time of any topic, decoded or skipped (the log's span does not depend on what is read)."""
        starts = [int(t.log_time_ns.min()) for t in self.topics.values() if t.count]
        starts += [t.first_ns for t in self.skipped.values()]
        return min(starts) if starts else 0

    @property
    def end_ns(self) -> int:
        ends = [int(t.log_time_ns.max()) for t in self.topics.values() if t.count]
        ends += [t.last_ns for t in self.skipped.values()]
        return max(ends) if ends else 0

    @property
    def seen_topics(self) -> set[str]:
        """Every topic the log has, decoded, skipped or undecodable (what the log's style is told from)."""
        return {*self.topics, *self.skipped, *self.undecodable}

    def topic_list(self) -> str:
        """Every topic of the log for a message: decoded, skipped, and those that could not be decoded (why)."""
        names = sorted({*self.topics, *self.skipped})
        names += [f"{t} (could not be decoded: {why})" for t, why in sorted(self.undecodable.items())]
        return ", ".join(names) or "none"


CHUNK_MAX_BYTES = 512 * 2**20  # no chunk decompresses to more than this, whatever it declares
CHUNK_MAX_RATIO = 200  # nor to more than this many times its compressed size (JSON logs compress 5 to 30 times)


def decompress_chunk(chunk: Chunk) -> bytes:
    """The chunk's records, bounded: a chunk that declares more than the limits is refused before it is inflated."""
    limit = min(CHUNK_MAX_BYTES, max(16 * 2**20, CHUNK_MAX_RATIO * len(chunk.data)))
    if chunk.compression and chunk.uncompressed_size > limit:
        raise ValueError(f"chunk declares {chunk.uncompressed_size} bytes from {len(chunk.data)} compressed, beyond "
                         f"the {limit}-byte limit (a decompression bomb?); not inflated")
    if chunk.compression == "":
        data = chunk.data
    elif chunk.compression == "zstd":
        import zstandard

        data = zstandard.ZstdDecompressor().decompress(chunk.data, max_output_size=chunk.uncompressed_size)
    elif chunk.compression == "lz4":
        import lz4.frame

        data = lz4.frame.decompress(chunk.data)
    else:
        raise ValueError(f"unsupported chunk compression {chunk.compression!r}")
    if len(data) != chunk.uncompressed_size:
        raise ValueError(f"chunk decompressed to {len(data)} bytes, expected {chunk.uncompressed_size}")
    if chunk.uncompressed_crc and zlib.crc32(data) != chunk.uncompressed_crc:
        raise ValueError("chunk CRC mismatch")
    return data


@dataclass
class _Collector:
    """Mutable accumulation state of one pass; frozen results are built from it at the end."""

    path: Path
    wanted: Callable[[str], bool] | None
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    times: dict[int, array] = field(default_factory=dict)  # int64 log times: 8 bytes each, not a list
    pending: dict[int, list[bytes]] = field(default_factory=dict)
    frames: dict[int, list[pl.DataFrame]] = field(default_factory=dict)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    attachments: dict[str, bytes] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    unknown_channel: int = 0
    dropped: dict[str, str] = field(default_factory=dict)  # topic -> why it could not be decoded
    bad_time: int = 0
    skipped: dict[int, list[int]] = field(default_factory=dict)  # channel -> [count, first, last] log time
    asked: dict[int, bool] = field(default_factory=dict)  # channel -> whether its topic is wanted (asked once)
    left_out: dict[int, dict[str, str]] = field(default_factory=dict)  # channel -> fields left out, and why
    json_shapes: JsonShapes = field(default_factory=JsonShapes)  # what each JSON schema's batches decoded to

    def channel(self, ch: Channel) -> None:
        old = self.channels.get(ch.id)
        if old is not None:
            if (old.topic, old.schema_id, old.message_encoding) != (ch.topic, ch.schema_id, ch.message_encoding):
                self.warnings.append(f"channel {ch.id} is declared again as topic {ch.topic} (first {old.topic}); "
                                     f"the first declaration is kept, so its messages may be mixed")
            return
        self.channels[ch.id] = ch
        self.times.setdefault(ch.id, array("q"))
        self.pending.setdefault(ch.id, [])
        self.frames.setdefault(ch.id, [])

    def keep(self, channel_id: int) -> bool:
        ch = self.channels.get(channel_id)
        if ch is None:
            self.unknown_channel += 1
            return False
        if self.wanted is not None:
            asked = self.asked.get(channel_id)
            if asked is None:
                asked = self.asked[channel_id] = bool(self.wanted(ch.topic))
            if not asked:
                return False
        return ch.topic not in self.dropped

    def skip(self, channel_id: int, log_time: int) -> None:
        """Count and time a message of a topic not asked for (declared channels only)."""
        if channel_id not in self.channels or log_time > INT64_MAX:
            return
        self.tally_skipped(channel_id, 1, log_time, log_time)

    def tally_skipped(self, channel_id: int, count: int, first: int, last: int) -> None:
        """Add `count` skipped messages of a declared channel, log times `first` to `last`."""
        seen = self.skipped.setdefault(channel_id, [0, first, last])
        seen[0] += count
        seen[1], seen[2] = min(seen[1], first), max(seen[2], last)

    def skipped_topics(self) -> dict[str, SkippedTopic]:
        """The topics not asked for; one whose schema no decoder can read is named undecodable instead, as it
        would have been had it been read (the log's summary says so, whether the analysis needs it or not)."""
        out: dict[str, SkippedTopic] = {}
        for cid, (count, first, last) in self.skipped.items():
            ch = self.channels[cid]
            schema = self.schemas.get(ch.schema_id)
            why = schema_problem(ch.message_encoding, schema.name if schema else "", schema.data if schema else b"",
                                 schema.encoding if schema else "")
            if why is not None or ch.topic in self.dropped:
                if ch.topic not in self.dropped:
                    self.undecodable(cid, why)
                continue
            have = out.get(ch.topic)
            if have is not None:
                count, first, last = have.count + count, min(have.first_ns, first), max(have.last_ns, last)
            out[ch.topic] = SkippedTopic(schema.name if schema else "", ch.message_encoding, count, first, last)
        return out

    def message(self, channel_id: int, log_time: int, data: bytes) -> None:
        if log_time > INT64_MAX:  # no clock reads 292 years past 1970: a corrupt time, not a message to keep
            self.bad_time += 1
            return
        self.times[channel_id].append(log_time)
        buf = self.pending[channel_id]
        buf.append(data)
        if len(buf) >= BATCH:
            self.flush(channel_id)

    def flush(self, channel_id: int) -> None:
        buf = self.pending[channel_id]
        if not buf:
            return
        ch = self.channels[channel_id]
        schema = self.schemas.get(ch.schema_id)
        decoder = DECODERS.get(ch.message_encoding)
        if decoder is None:
            self.undecodable(channel_id, f"message encoding {ch.message_encoding!r} has no decoder "
                                         f"(known: {sorted(DECODERS)})")
            return
        args = (buf, schema.name if schema else "", schema.data if schema else b"", schema.encoding if schema else "")
        try:
            frame = decode_json(*args, shapes=self.json_shapes) if decoder is decode_json else decoder(*args)
            if isinstance(frame, Decoded):
                self.left_out.setdefault(channel_id, {}).update(frame.left_out)
                frame = frame.frame
        except DecodeError as err:
            self.undecodable(channel_id, str(err))
            return
        except Exception as err:  # a decoder library's own failure: this topic is lost, never the log
            self.undecodable(channel_id, f"the {ch.message_encoding} decoder failed ({type(err).__name__}: {err})")
            return
        self.frames[channel_id].append(frame)
        self.pending[channel_id] = []

    def undecodable(self, channel_id: int, why: str) -> None:
        """A topic that cannot be decoded is left out with a warning; the analysis says so if it needs it."""
        ch = self.channels[channel_id]
        self.warnings.append(f"topic {ch.topic} could not be decoded and was left out: {why}")
        self.dropped[ch.topic] = why
        self.pending[channel_id], self.frames[channel_id] = [], []
        self.times[channel_id] = array("q")

    def record(self, record) -> None:
        """One record outside a chunk (chunks, statistics and the footer are the pass's own)."""
        if isinstance(record, Message):
            if self.keep(record.channel_id):
                self.message(record.channel_id, record.log_time, record.data)
            elif self.wanted is not None:
                self.skip(record.channel_id, record.log_time)
        elif isinstance(record, Schema):
            self.schemas.setdefault(record.id, record)
        elif isinstance(record, Channel):
            self.channel(record)
        elif isinstance(record, Metadata):
            self.metadata[record.name] = dict(record.metadata)
        elif isinstance(record, Attachment):
            self.attachments[record.name] = bytes(record.data)

    def note_dropped_messages(self) -> None:
        if self.bad_time:
            self.warnings.append(f"{self.bad_time} messages with a log time past 2^63 ns were dropped")
        if self.unknown_channel:
            self.warnings.append(f"{self.unknown_channel} messages on undeclared channels were ignored")

    def indexed_chunk(self, data: bytes, indexes: list[MessageOffsets]) -> bool:
        """The messages of one decompressed chunk taken at the offsets its message indexes give, in vectorised steps
        (no Python per record but one slice per kept message); the other records (schemas, channels) walked in the
        spans between the messages. False, with nothing taken, where the indexes do not account for the chunk's
        records exactly (then it is walked record by record)."""
        found = indexed_messages(data, indexes)
        if found is None:
            return False
        offs, length, channel, log_time, gaps = found
        for lo, hi in gaps:  # schemas and channels, before the messages they declare
            self.chunk_records(data[lo:hi])
        for cid in np.unique(channel).tolist():
            sel = np.flatnonzero(channel == cid)
            if cid not in self.channels:
                self.unknown_channel += len(sel)
            elif self.keep(cid):
                first, stop = (offs[sel] + _MESSAGE_HEAD).tolist(), (offs[sel] + 9 + length[sel]).tolist()
                self.messages(cid, log_time[sel], [data[a: b] for a, b in zip(first, stop, strict=True)])
            elif self.wanted is not None:
                ok = log_time[sel][log_time[sel] <= INT64_MAX]
                if len(ok):
                    self.tally_skipped(cid, len(ok), int(ok.min()), int(ok.max()))
        return True

    def messages(self, channel_id: int, log_time: np.ndarray, data: list[bytes]) -> None:
        """`message` for many messages of one kept channel at once, in file order, flushed at the same batch sizes."""
        good = log_time <= INT64_MAX
        self.bad_time += int((~good).sum())
        if not good.all():
            data = [d for d, g in zip(data, good.tolist(), strict=True) if g]
            log_time = log_time[good]
        self.times[channel_id].frombytes(log_time.astype(np.int64).tobytes())
        at = 0
        while at < len(data):
            buf = self.pending[channel_id]
            take = BATCH - len(buf)
            buf.extend(data[at: at + take])
            at += take
            if len(buf) >= BATCH:
                self.flush(channel_id)

    def chunk_records(self, data: bytes) -> None:
        """Walk the records of one decompressed chunk."""
        off, end = 0, len(data)
        unpack_head, unpack_msg = _HEAD.unpack_from, _MSG.unpack_from
        while off + 9 <= end:
            op, length = unpack_head(data, off)
            body = off + 9
            if op == 0:
                raise ValueError(f"zero-filled data at byte {off} of the chunk (no record has opcode 0)")
            if body + length > end:
                raise ValueError("record runs past the end of its chunk")
            if op == OP_MESSAGE:
                ch, _seq, log_time, _pub = unpack_msg(data, body)
                if self.keep(ch):
                    self.message(ch, log_time, data[body + 22: body + length])
                elif self.wanted is not None:
                    self.skip(ch, log_time)
            elif op == OP_SCHEMA:
                s = Schema.read(ReadDataStream(io.BytesIO(data[body: body + length])))
                self.schemas[s.id] = s
            elif op == OP_CHANNEL:
                self.channel(Channel.read(ReadDataStream(io.BytesIO(data[body: body + length]))))
            off = body + length


_MESSAGE_HEAD = 9 + 22  # opcode, length; channel, sequence, log time, publish time


@dataclass(frozen=True)
class MessageOffsets:
    """A message index record: its channel and the offset of each of its messages in the chunk before it."""

    channel_id: int
    offsets: np.ndarray  # int64


def message_offsets(body: bytes) -> MessageOffsets:
    """A message index record's body (channel u16, byte length u32, then log time u64 and offset u64 per message)
    read with numpy, where the mcap library reads it entry by entry in Python."""
    channel_id, nbytes = struct.unpack_from("<HI", body)
    if 6 + nbytes > len(body) or nbytes % 16:
        raise ValueError(f"message index of channel {channel_id} claims {nbytes} bytes of entries in a record of "
                         f"{len(body)}")
    pairs = np.frombuffer(body, "<u8", nbytes // 8, 6).reshape(-1, 2)
    return MessageOffsets(channel_id, pairs[:, 1].astype(np.int64))


_RECORD_TYPES = {Opcode.ATTACHMENT: Attachment, Opcode.ATTACHMENT_INDEX: AttachmentIndex, Opcode.CHANNEL: Channel,
                 Opcode.CHUNK: Chunk, Opcode.CHUNK_INDEX: ChunkIndex, Opcode.DATA_END: DataEnd,
                 Opcode.FOOTER: Footer, Opcode.HEADER: Header, Opcode.METADATA: Metadata,
                 Opcode.METADATA_INDEX: MetadataIndex, Opcode.SCHEMA: Schema, Opcode.STATISTICS: Statistics,
                 Opcode.SUMMARY_OFFSET: SummaryOffset}


def stream_records(fh, size: int):
    """The file's records in file order up to its footer, as the mcap library's StreamReader gives them with
    `emit_chunks` (its record classes; unknown opcodes skipped), but each message index as MessageOffsets read in
    one numpy step. Raises at the first record the file cuts short or whose length is past the file's size."""
    if fh.read(len(MAGIC)) != MAGIC:
        raise ValueError("no MCAP magic at the start")
    while True:
        head = fh.read(9)
        if len(head) < 9:
            raise EOFError("the file ends inside a record's header")
        op, length = _HEAD.unpack(head)
        if length > size:
            raise ValueError(f"a record (opcode {op}) claims {length} bytes in a file of {size}")
        body = fh.read(length)
        if len(body) < length:
            raise EOFError(f"the file ends inside a record (opcode {op}) of {length} bytes")
        if op == Opcode.MESSAGE_INDEX:
            yield message_offsets(body)
        elif op == Opcode.MESSAGE:
            yield Message.read(ReadDataStream(io.BytesIO(body)), length)
        elif op in _RECORD_TYPES:
            record = _RECORD_TYPES[op].read(ReadDataStream(io.BytesIO(body)))
            yield record
            if op == Opcode.FOOTER:
                return


def indexed_messages(data: bytes, indexes: list[MessageOffsets]):
    """The message records of a decompressed chunk from its message indexes: (offsets, record lengths, channel ids,
    log times (uint64), the spans between messages that hold other records), in file order; None where the indexes
    do not account for the chunk's records exactly (an offset past the end, not a message record, overlapping, a
    channel other than its index's, or a span between messages that is not whole records)."""
    n = len(data)
    offs = np.concatenate([ix.offsets for ix in indexes])
    owner = np.repeat([ix.channel_id for ix in indexes], [len(ix.offsets) for ix in indexes])
    if not len(offs) or offs.min() < 0 or offs.max() + _MESSAGE_HEAD > n:
        return None
    order = np.argsort(offs, kind="stable")
    offs, owner = offs[order], owner[order]
    raw = np.frombuffer(data, np.uint8)
    at = offs[:, None] + np.arange(_MESSAGE_HEAD)
    head = raw[at]  # (m, 31): each message's opcode, length and fixed fields
    length = np.ascontiguousarray(head[:, 1:9]).view("<u8")[:, 0].astype(np.int64)
    channel = np.ascontiguousarray(head[:, 9:11]).view("<u2")[:, 0].astype(np.int64)
    log_time = np.ascontiguousarray(head[:, 15:23]).view("<u8")[:, 0]
    ends = offs + 9 + length
    if (np.any(head[:, 0] != OP_MESSAGE) or np.any(length < 22) or ends.max() > n or np.any(ends[:-1] > offs[1:])
            or np.any(channel != owner)):
        return None
    starts = np.concatenate([[0], ends])
    stops = np.concatenate([offs, [n]])
    held = np.flatnonzero(stops > starts)  # spans that hold records other than messages (rarely any)
    gaps = list(zip(starts[held].tolist(), stops[held].tolist(), strict=True))
    if any(not _whole_records(data, a, b) for a, b in gaps):
        return None
    return offs, length, channel, log_time, gaps


def _whole_records(data: bytes, lo: int, hi: int) -> bool:
    """Whether data[lo:hi] is a run of whole records none of which is a message (the index would have named it)."""
    off = lo
    while off < hi:
        if off + 9 > hi:
            return False
        op, length = _HEAD.unpack_from(data, off)
        if op in (0, OP_MESSAGE) or off + 9 + length > hi:
            return False
        off += 9 + length
    return True


def _frames_to_topic(col: _Collector, cid: int) -> TopicData:
    col.flush(cid)
    ch = col.channels[cid]
    schema = col.schemas.get(ch.schema_id)
    frames = [f for f in col.frames[cid] if f.width]
    frame = pl.concat(frames, how="diagonal_relaxed") if frames else pl.DataFrame()
    return TopicData(ch.topic, schema.name if schema else "", ch.message_encoding,
                     np.frombuffer(col.times[cid], dtype=np.int64).copy(), frame, dict(col.left_out.get(cid, {})))


class _Hashing:
    """A file read front to back, hashed on the way, so the log is read once for both."""

    def __init__(self, fh) -> None:
        self.fh, self.hash, self.pos = fh, hashlib.sha256(), 0

    def read(self, n: int = -1) -> bytes:
        data = self.fh.read(n)
        self.hash.update(data)
        self.pos += len(data)
        return data

    def tell(self) -> int:
        return self.pos

    def finish(self) -> str:
        """Hash what the reader left unread, and return the whole file's digest."""
        while self.read(1 << 20):
            pass
        return self.hash.hexdigest()


def file_sha256(path: Path) -> str:
    """The file's sha256 without decoding it (the batch's check that a log has not changed since its summary)."""
    with open(path, "rb") as fh:
        return _Hashing(fh).finish()


def read_log(path: Path | str, topics: Iterable[str] | Callable[[str], bool] | None = None) -> RawLog:
    """Read a log, optionally only some topics (names, or a test of a name): the others are counted and timed,
    not decoded, so a topic not asked for never fails the read. Raises LogReadError when nothing usable can be
    read."""
    path = Path(path)
    fh, size = _open_log(path)
    with fh:
        col = _Collector(path, set(topics).__contains__ if topics is not None and not callable(topics) else topics)
        hashing = _Hashing(fh)
        ended = _read_records(hashing, col, size)
        ended.tail_ok = ended.complete and _tail_ok(hashing, size, col)
        col.note_dropped_messages()
        result = {cid: _frames_to_topic(col, cid) for cid in col.channels
                  if col.wanted is None or col.wanted(col.channels[cid].topic)}
        digest = hashing.finish()
    _check_completeness(col, ended, result)
    if not any(t.count for t in result.values()) and not col.skipped:  # else the caller names what it missed
        detail = "; ".join(col.warnings) if col.warnings else "no messages"
        raise LogReadError(f"{path}: no readable messages ({detail})")
    topics_out = _merge_channels(result, col)
    skipped = col.skipped_topics()  # before the warnings are frozen: it may find more topics that cannot be decoded
    return RawLog(path, topics_out, col.metadata, col.attachments, tuple(col.warnings), ended.complete, size,
                  dict(col.dropped), ended.intact, digest, skipped)


@dataclass
class _Ending:
    """How the pass over a file ended."""

    complete: bool = False  # the footer was reached
    bad_chunks: int = 0
    stats: Statistics | None = None
    tail_ok: bool = False  # the closing magic follows the footer, and nothing after it

    @property
    def intact(self) -> bool:
        return self.complete and self.tail_ok and not self.bad_chunks


def _open_log(path: Path):
    """The file opened at its start, with its size; an error unless it begins as an MCAP file."""
    try:
        size = path.stat().st_size
        fh = open(path, "rb")
    except OSError as err:
        raise LogReadError(f"{path}: cannot open: {err.strerror or err}") from err
    head = fh.read(len(MAGIC))
    if head != MAGIC:
        fh.close()
        raise LogReadError(f"{path}: empty file" if not head else f"{path}: not an MCAP file (bad magic bytes)")
    fh.seek(0)
    return fh, size


def _read_records(fh: _Hashing, col: _Collector, size: int) -> _Ending:
    """Every record up to the footer into `col`; a file that ends early or breaks is read up to where it does. A
    chunk is read once the message indexes that follow it have come (the next record that is not one)."""
    ended = _Ending()
    chunk: Chunk | None = None
    indexes: list[MessageOffsets] = []
    try:
        for record in stream_records(fh, size):
            if chunk is not None and isinstance(record, MessageOffsets):
                indexes.append(record)
                continue
            if chunk is not None:
                ended.bad_chunks += not _read_chunk(col, chunk, indexes)
                chunk, indexes = None, []
            if isinstance(record, Footer):
                ended.complete = True
                break  # what follows the footer (the closing magic) is not a record
            if isinstance(record, Chunk):
                chunk = record
            elif isinstance(record, Statistics):
                ended.stats = record
            elif not isinstance(record, MessageOffsets):
                col.record(record)
    except LogReadError:
        raise
    except Exception as err:
        col.warnings.append(f"file ends early or is damaged at about byte {fh.tell()} of {size} "
                            f"({type(err).__name__}: {err}); read what came before")
    if chunk is not None:  # the last chunk before the file ended or broke, its indexes as far as they came
        ended.bad_chunks += not _read_chunk(col, chunk, indexes)
    return ended


def _read_chunk(col: _Collector, chunk: Chunk, indexes: list[MessageOffsets] = ()) -> bool:
    """The chunk's records into `col`, at its message indexes' offsets where they account for it exactly, else
    record by record; False (with a warning) when it is damaged and was skipped."""
    try:
        data = decompress_chunk(chunk)
        if not (indexes and col.indexed_chunk(data, indexes)):
            col.chunk_records(data)
    except LogReadError:
        raise
    except Exception as err:
        col.warnings.append(f"skipped a damaged chunk ({err}) covering log time "
                            f"{chunk.message_start_time}..{chunk.message_end_time} ns")
        return False
    return True


def _tail_ok(fh: _Hashing, size: int, col: _Collector) -> bool:
    """Whether the closing magic follows the footer and the file ends there; a warning where not."""
    if fh.read(len(MAGIC)) != MAGIC:
        col.warnings.append("the closing magic bytes after the footer are missing or damaged (file cut "
                            "short?); read what it holds")
        return False
    if (after := size - fh.tell()) == 0:
        return True
    kind = "another MCAP recording" if fh.read(len(MAGIC)) == MAGIC else "data"
    col.warnings.append(f"{after} bytes of {kind} after the end of the first recording (its footer) were not read")
    return False


def _check_completeness(col: _Collector, ended: _Ending, result: dict[int, TopicData]) -> None:
    """Warn of a file not closed properly, and of topics with fewer or more messages than its summary says."""
    if not ended.complete and not any(w.startswith("file ends early") for w in col.warnings):
        col.warnings.append("file has no footer: it was not closed properly; read what it holds")
    if ended.stats is None or ended.bad_chunks:
        return
    for cid, n in ended.stats.channel_message_counts.items():
        got = len(col.times.get(cid, ()))
        if cid in result and got != n and col.channels[cid].topic not in col.dropped:
            col.warnings.append(f"topic {col.channels[cid].topic}: read {got} messages, summary says {n}")


def _merge_channels(result: dict[int, TopicData], col: _Collector) -> dict[str, TopicData]:
    """One series per topic: several channels may carry one topic, their messages joined in file order."""
    topics_out: dict[str, TopicData] = {}
    for t in result.values():
        have = topics_out.get(t.topic)
        if t.topic in col.dropped or (have is not None and not t.count):
            continue
        if have is None or not have.count:
            topics_out[t.topic] = t
            continue
        if have.schema_name != t.schema_name:
            col.warnings.append(f"topic {t.topic} comes on channels of schemas {have.schema_name} and "
                                f"{t.schema_name}; their messages were merged")
        frames = [f for f in (have.frame, t.frame) if f.width]
        topics_out[t.topic] = TopicData(t.topic, have.schema_name, have.message_encoding,
                                        np.concatenate([have.log_time_ns, t.log_time_ns]),
                                        pl.concat(frames, how="diagonal_relaxed") if frames else pl.DataFrame(),
                                        {**have.left_out, **t.left_out})
    return topics_out
