"""Writing JSON-encoded MCAP files atomically, with schemas from `schemas/`."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from mcap.writer import CompressionType, Writer

from ..resources import schema_text


@dataclass(frozen=True)
class TopicSeries:
    """Messages of one topic: `log_time_ns` (n,) int64 and one JSON payload (bytes) per message."""

    topic: str
    schema_name: str
    log_time_ns: np.ndarray
    payloads: Sequence[bytes]
    schema_data: bytes | None = None  # None: the shipped schema of that name


@dataclass(frozen=True)
class Attachment:
    name: str
    media_type: str
    data: bytes
    log_time_ns: int = 0


@dataclass(frozen=True)
class McapContent:
    """What goes into a new MCAP file besides its messages."""

    series: Sequence[TopicSeries]
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    attachments: Sequence[Attachment] = ()
    profile: str = ""


def json_payloads(fmt: str, *columns: Iterable) -> list[bytes]:
    """Format one JSON object per row from a %-format string and equal-length columns."""
    return [(fmt % row).encode() for row in zip(*columns, strict=True)]


def atomic_output(path: Path):
    """A temporary file beside `path`, renamed onto it only by `commit_atomic`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    os.close(fd)
    return Path(tmp)


def commit_atomic(tmp: Path, path: Path) -> None:
    """Give the finished temporary file ordinary permissions and move it onto its final name."""
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    os.replace(tmp, path)


def write_bytes_atomic(path: Path, data: bytes) -> None:
    """Write a whole file so that a reader sees either nothing or all of it."""
    tmp = atomic_output(path)
    try:
        tmp.write_bytes(data)
        commit_atomic(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_mcap(path: Path, content: McapContent, chunk_size: int = 1 << 20) -> None:
    """Write messages of all series merged in log-time order, zstd-chunked with a full summary and index.

    The mcap library's writer, kept here (not `records.RecordWriter`) so that the committed sample logs
    regenerate byte for byte."""
    path = Path(path)
    tmp = atomic_output(path)
    try:
        with open(tmp, "wb") as fh:
            w = Writer(fh, chunk_size=chunk_size, compression=CompressionType.ZSTD)
            w.start(profile=content.profile, library="dpfdi-batch")
            schema_ids: dict[str, int] = {}
            channel_ids = []
            for s in content.series:
                if s.schema_name not in schema_ids:
                    data = s.schema_data if s.schema_data is not None else schema_text(s.schema_name).encode()
                    schema_ids[s.schema_name] = w.register_schema(s.schema_name, "jsonschema", data)
                channel_ids.append(w.register_channel(s.topic, "json", schema_ids[s.schema_name]))
            times = np.concatenate([np.asarray(s.log_time_ns, dtype=np.int64) for s in content.series])
            which = np.concatenate([np.full(len(s.log_time_ns), i) for i, s in enumerate(content.series)])
            index = np.concatenate([np.arange(len(s.log_time_ns)) for s in content.series])
            order = np.lexsort((index, which, times))
            seq = [0] * len(content.series)
            for ch, i, t in zip(which[order].tolist(), index[order].tolist(), times[order].tolist(), strict=True):
                w.add_message(channel_ids[ch], log_time=t, data=content.series[ch].payloads[i],
                              publish_time=t, sequence=seq[ch])
                seq[ch] += 1
            for a in content.attachments:
                w.add_attachment(a.log_time_ns, a.log_time_ns, a.name, a.media_type, a.data)
            for name, data in content.metadata.items():
                w.add_metadata(name, data)
            w.finish()
        commit_atomic(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
