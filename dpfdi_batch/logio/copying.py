"""Copying an MCAP log with new records added, at about the cost of a file copy.

An intact input is copied byte for byte up to its Data End record (so every offset in its summary still
holds), then the new records follow, and a summary section of the input's summary records plus the new ones
closes the file. An input that cannot be copied that way (no summary, a damaged or cut-off file, bytes after
its footer) is re-packed from what is readable: records walked one by one, chunks whose CRC holds copied as they
are with fresh message indexes, damaged chunks and unknown records left out.
"""

from __future__ import annotations

import io
import struct
import zlib
from array import array
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

import numpy as np
from mcap.data_stream import ReadDataStream
from mcap.records import Attachment, Channel, Chunk, Metadata, Schema, Statistics

from ..errors import LogReadError
from .reader import decompress_chunk
from .records import (
    MAGIC,
    OP_CHANNEL,
    OP_CHUNK,
    OP_CHUNK_INDEX,
    OP_MESSAGE,
    OP_SCHEMA,
    OP_STATISTICS,
    SUMMARY_GROUPS,
    Payloads,
    RecordWriter,
)

OP_HEADER, OP_FOOTER, OP_ATTACHMENT, OP_METADATA, OP_DATA_END = 0x01, 0x02, 0x09, 0x0C, 0x0F
_HEAD = struct.Struct("<BQ")
FOOTER_BYTES = 9 + 20
DATA_END_BYTES = 9 + 4
BLOCK = 8 << 20


@dataclass(frozen=True)
class CopyPlan:
    """How a log will be copied: `verbatim` (its data section as it is) or re-packed, and why not verbatim."""

    verbatim: bool
    reason: str = ""
    data_end: int = 0  # where the input's Data End record starts
    data_crc: int = 0  # the input's data section CRC (0: not given)
    summary: dict[int, list[bytes]] | None = None
    stats: Statistics | None = None
    next_schema: int = 1
    next_channel: int = 1


def _stream(body: bytes) -> ReadDataStream:
    return ReadDataStream(io.BytesIO(body))


def _records(data: bytes) -> list[tuple[int, bytes]]:
    """(opcode, framed record) of a run of records that must parse exactly to its end."""
    out, off = [], 0
    while off < len(data):
        op, length = _HEAD.unpack_from(data, off)
        end = off + 9 + length
        if end > len(data):
            raise ValueError("a summary record runs past its section")
        out.append((op, data[off:end]))
        off = end
    return out


def plan_copy(path: Path, intact: bool) -> CopyPlan:
    """Check, from the file's tail and summary alone, whether `path` can be copied verbatim; `intact` is the
    reader's word that every chunk was read whole and nothing follows the footer."""
    if not intact:
        return CopyPlan(False, "the reader found the input damaged, cut short or followed by other data")
    try:
        with open(path, "rb") as fh:
            size = fh.seek(0, io.SEEK_END)
            if size < 2 * len(MAGIC) + FOOTER_BYTES:
                return CopyPlan(False, "the input is too short to hold a footer")
            fh.seek(size - len(MAGIC) - FOOTER_BYTES)
            tail = fh.read(FOOTER_BYTES + len(MAGIC))
            op, length, summary_start, offsets_start, summary_crc = struct.unpack_from("<BQQQI", tail)
            if tail[-8:] != MAGIC or op != OP_FOOTER or length != 20:
                return CopyPlan(False, "the input does not end with a footer and the closing magic")
            footer_at = size - len(MAGIC) - FOOTER_BYTES
            if summary_start == 0:
                return CopyPlan(False, "the input has no summary section")
            if not (DATA_END_BYTES + len(MAGIC) <= summary_start <= footer_at):
                return CopyPlan(False, "the input's footer points outside the file")
            fh.seek(summary_start - DATA_END_BYTES)
            data_end = fh.read(DATA_END_BYTES)
            dop, dlen, data_crc = struct.unpack("<BQI", data_end)
            if dop != OP_DATA_END or dlen != 4:
                return CopyPlan(False, "no Data End record before the input's summary")
            summary = fh.read(footer_at - summary_start)
    except OSError as err:
        raise LogReadError(f"{path}: cannot read it for the annotated copy ({err.strerror or err})") from err
    if summary_crc and zlib.crc32(tail[:25], zlib.crc32(summary)) != summary_crc:
        return CopyPlan(False, "the input's summary section fails its CRC")
    end = (offsets_start - summary_start) if offsets_start else len(summary)
    try:
        records = _records(summary[:end])
    except (ValueError, struct.error):
        return CopyPlan(False, "the input's summary section does not parse")
    groups: dict[int, list[bytes]] = {op: [] for op in SUMMARY_GROUPS}
    stats, schema_ids, channels = None, set(), {}
    try:
        for op, rec in records:
            if op == OP_STATISTICS:
                stats = Statistics.read(_stream(rec[9:]))
            elif op in groups:
                groups[op].append(rec)
                if op == OP_SCHEMA:
                    schema_ids.add(Schema.read(_stream(rec[9:])).id)
                elif op == OP_CHANNEL:
                    ch = Channel.read(_stream(rec[9:]))
                    channels[ch.id] = ch
    except Exception:
        return CopyPlan(False, "a record of the input's summary does not parse")
    if stats is None:
        return CopyPlan(False, "the input's summary has no statistics")
    if set(stats.channel_message_counts) - set(channels):
        return CopyPlan(False, "the input's summary does not list every channel")
    if any(c.schema_id and c.schema_id not in schema_ids for c in channels.values()):
        return CopyPlan(False, "the input's summary does not list every schema")
    if stats.message_count and not groups[OP_CHUNK_INDEX]:
        return CopyPlan(False, "the input's messages are not chunked and indexed")
    groups[OP_STATISTICS] = []
    return CopyPlan(True, "", summary_start - DATA_END_BYTES, data_crc, groups, stats,
                    max(schema_ids, default=0) + 1, max(channels, default=0) + 1)


def copy_log(source: Path, fh: BinaryIO, plan: CopyPlan, add: Callable[[RecordWriter], None]) -> None:
    """Write `source` into `fh` by `plan`, then what `add` writes with the writer, then the summary."""
    with open(source, "rb") as fin:
        w = _copy_verbatim(source, fin, fh, plan) if plan.verbatim else _repack(fin, fh)
        add(w)
        w.finish()


def _copy_verbatim(source: Path, fin: BinaryIO, fh: BinaryIO, plan: CopyPlan) -> RecordWriter:
    w = RecordWriter(fh, summary={op: list(v) for op, v in plan.summary.items()}, stats=plan.stats,
                     next_schema=plan.next_schema, next_channel=plan.next_channel)
    left = plan.data_end
    while left > 0:
        block = fin.read(min(BLOCK, left))
        if not block:
            raise LogReadError(f"{source}: changed while it was copied (ends early)")
        w.raw(block)
        left -= len(block)
    if plan.data_crc and w.crc != plan.data_crc:
        raise LogReadError(f"{source}: its data section fails its CRC, so its indexes cannot be trusted")
    return w


def _repack(fin: BinaryIO, fh: BinaryIO) -> RecordWriter:
    """Walk the input's records and write what is readable; its own summary and indexes are not used."""
    w = RecordWriter(fh)
    seen: dict[int, set[int]] = {OP_SCHEMA: set(), OP_CHANNEL: set()}  # ids declared, by record kind
    loose: list[tuple[int, int, int, int, bytes]] = []  # messages outside chunks, re-packed at the end
    w.raw(MAGIC)
    header = False

    def declare(op: int, rec: bytes) -> None:
        """A schema or channel the first time its id is met; a later declaration of the id is left out."""
        rid = (Schema if op == OP_SCHEMA else Channel).read(_stream(rec[9:])).id
        if rid not in seen[op]:
            seen[op].add(rid)
            w.declare(op, rec, rid)

    size = fin.seek(0, io.SEEK_END)
    fin.seek(len(MAGIC))
    while True:
        head = fin.read(9)
        if len(head) < 9:
            break
        op, length = _HEAD.unpack(head)
        if fin.tell() + length > size:
            break  # cut short (or a damaged length): keep what came before
        body = fin.read(length)
        rec = head + body
        try:
            if op == OP_HEADER and not header:
                w.raw(rec)
                header = True
            elif op in (OP_SCHEMA, OP_CHANNEL):
                declare(op, rec)
            elif op == OP_CHUNK:
                _copy_chunk(w, rec, declare)
            elif op == OP_MESSAGE:
                ch, seq, log_time, pub = struct.unpack_from("<HIQQ", body)
                if ch in seen[OP_CHANNEL]:
                    loose.append((ch, seq, log_time, pub, body[22:]))
            elif op == OP_ATTACHMENT:
                a = Attachment.read(_stream(body))
                w.add_attachment(a.name, a.media_type, a.data, a.log_time, a.create_time)
            elif op == OP_METADATA:
                m = Metadata.read(_stream(body))
                w.add_metadata(m.name, m.metadata)
            elif op in (OP_DATA_END, OP_FOOTER):
                break
        except Exception:
            continue
    if not header:
        raise LogReadError(f"{fin.name}: has no readable header record")
    if loose:
        cols = list(zip(*loose, strict=True))
        w.add_messages(np.array(cols[0]), np.array(cols[1]), np.array(cols[2], dtype=np.uint64),
                       np.array(cols[3], dtype=np.uint64), Payloads.of(list(cols[4])))
    return w


def _copy_chunk(w: RecordWriter, rec: bytes, declare: Callable[[int, bytes], None]) -> None:
    """A chunk whose CRC holds is copied as it is, with message indexes made from its own records."""
    chunk = Chunk.read(_stream(rec[9:]))
    data = decompress_chunk(chunk)
    chs, times, offs = array("H"), array("Q"), array("Q")
    off = 0
    while off + 9 <= len(data):
        op, length = _HEAD.unpack_from(data, off)
        end = off + 9 + length
        if op == 0 or end > len(data):
            raise ValueError("damaged records inside a chunk")
        if op == OP_MESSAGE:
            ch, _seq, log_time = struct.unpack_from("<HIQ", data, off + 9)
            chs.append(ch)
            times.append(log_time)
            offs.append(off)
        elif op in (OP_SCHEMA, OP_CHANNEL):
            declare(op, data[off:end])  # declared again outside the chunk: harmless, and the summary has it
        off = end
    if not chs:
        return
    w.add_chunk([rec], chunk.message_start_time, chunk.message_end_time, chunk.compression, len(chunk.data),
                chunk.uncompressed_size, np.frombuffer(chs, dtype=np.uint16), np.frombuffer(times, dtype=np.uint64),
                np.frombuffer(offs, dtype=np.uint64))
