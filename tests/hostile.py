"""A seeded corpus of hostile logs: each a function that writes one file and says what a user should get.

Built from one short simulated log (`base`), rewritten message by message with the mcap library (so every
other record stays valid), or with raw bytes spliced in where the hostility is in the file's structure.
"""

from __future__ import annotations

import json
import struct
import zlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.reader import make_reader
from mcap.records import Chunk
from mcap.writer import CompressionType, Writer

SEED = 20261214
T0 = 1_765_000_000_000_000_000  # ns: the base log's start, where added messages go


@dataclass(frozen=True)
class Hostile:
    """One case: how to build it from the base log, the exit codes acceptable, and a phrase the output or the
    summary's warnings must hold (what the user is told)."""

    name: str
    build: Callable[[Path, Path], None]
    exit_codes: tuple[int, ...]
    told: str
    unread: str = ""  # a topic the analysis does not read: its messages are never decoded, so never told of


def rewrite(base: Path, out: Path, payload: Callable[[str, int, bytes], bytes] | None = None,
            extra: Callable[[Writer], None] | None = None) -> None:
    """Copy `base` message by message, `payload(topic, index, data)` replacing each payload; `extra(writer)` may
    add channels and messages; attachments and metadata are kept."""
    with open(base, "rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        with open(out, "wb") as oh:
            w = Writer(oh, compression=CompressionType.ZSTD)
            w.start()
            schemas, channels, counts = {}, {}, {}
            for sid, s in summary.schemas.items():
                schemas[sid] = w.register_schema(s.name, s.encoding, s.data)
            for cid, c in summary.channels.items():
                channels[cid] = w.register_channel(c.topic, c.message_encoding, schemas[c.schema_id])
            for _s, channel, m in reader.iter_messages(log_time_order=False):
                i = counts.get(channel.topic, 0)
                counts[channel.topic] = i + 1
                data = payload(channel.topic, i, m.data) if payload else m.data
                w.add_message(channels[channel.id], m.log_time, data, m.publish_time, m.sequence)
            for a in reader.iter_attachments():
                w.add_attachment(a.log_time, a.create_time, a.name, a.media_type, a.data)
            for md in reader.iter_metadata():
                w.add_metadata(md.name, md.metadata)
            if extra:
                extra(w)
            w.finish()


def _splice_after_header(base: Path, out: Path, record: bytes) -> None:
    data = base.read_bytes()
    (length,) = struct.unpack_from("<Q", data, 9)
    at = 8 + 9 + length  # magic, then the header record
    out.write_bytes(data[:at] + record + data[at:])


def _chunk(compressed: bytes, declared: int, crc: int = 0) -> bytes:
    b = RecordBuilder()
    Chunk(compression="zstd", data=compressed, message_end_time=0, message_start_time=0, uncompressed_crc=crc,
          uncompressed_size=declared).write(b)
    return b.end()


def bomb(base: Path, out: Path) -> None:
    """A 1 MiB run of zeros compressed to a few hundred bytes, declared as 2 GiB."""
    _splice_after_header(base, out, _chunk(zstandard.ZstdCompressor().compress(b"\0" * (1 << 20)), 2**31))


def zero_chunk(base: Path, out: Path) -> None:
    """An honest chunk (size and CRC right) whose 8 MiB are all zeros: no records, only a zero run."""
    raw = b"\0" * (8 << 20)
    _splice_after_header(base, out, _chunk(zstandard.ZstdCompressor().compress(raw), len(raw), zlib.crc32(raw)))


def concatenated(base: Path, out: Path) -> None:
    out.write_bytes(base.read_bytes() * 2)


def _extra_channel(topic: str, encoding: str, schema: tuple[str, str, bytes], messages: list[tuple[int, bytes]]):
    """An `extra` for `rewrite`: one more channel on `topic` (its schema's name, encoding and data) with
    `messages` (log time, payload)."""
    def extra(w: Writer) -> None:
        cid = w.register_channel(topic, encoding, w.register_schema(*schema))
        for log_time, data in messages:
            w.add_message(cid, log_time, data, 0)
    return extra


def deep_json_unused(base: Path, out: Path) -> None:
    rewrite(base, out, extra=_extra_channel("/junk", "json", ("junk", "jsonschema", b"{}"),
                                            [(T0 + k, b"[" * 100_000 + b"]" * 100_000) for k in range(3)]))


def deep_json_wind(base: Path, out: Path) -> None:
    rewrite(base, out, lambda topic, i, d: b'{"speed": ' + b"[" * 100_000 + b"]" * 100_000 + b"}"
            if topic == "/environment/wind" and i == 7 else d)


def strings_in_thrust(base: Path, out: Path) -> None:
    rng = np.random.default_rng(SEED)
    bad = set(rng.choice(400, 12, replace=False).tolist())

    def payload(topic: str, i: int, d: bytes) -> bytes:
        if topic != "/thrusters/command" or i not in bad:
            return d
        doc = json.loads(d)
        doc["thrust"][int(rng.integers(len(doc["thrust"])))] = "n/a"
        return json.dumps(doc).encode()
    rewrite(base, out, payload)


def pose_1e300(base: Path, out: Path) -> None:
    rewrite(base, out, lambda topic, i, d: b'{"x":1e300,"y":1e300,"psi":0.1}'
            if topic == "/vessel/pose" and i in (3000, 3001, 3002) else d)


def unknown_encoding_unused(base: Path, out: Path) -> None:
    rewrite(base, out, extra=_extra_channel("/camera/blob", "cbor", ("blob", "", b""),
                                            [(T0 + k, b"\xa1\x61a\x01") for k in range(5)]))


def _bad_descriptor(topic: str):
    """A protobuf channel on `topic` whose file descriptor set does not parse, with one message."""
    return _extra_channel(topic, "protobuf", ("vision.Detections", "protobuf", b"not a descriptor set"),
                          [(T0 + 500_000_000, b"\x08\x01")])


def bad_descriptor_unused(base: Path, out: Path) -> None:
    rewrite(base, out, extra=_bad_descriptor("/camera/detections"))


def bad_descriptor_wind(base: Path, out: Path) -> None:
    """The wind topic also on a protobuf channel no decoder can read: the topic is lost, and said so."""
    rewrite(base, out, extra=_bad_descriptor("/environment/wind"))


def far_future_times(base: Path, out: Path) -> None:
    """A few messages whose log time is 2^64 - 1 among good ones."""
    rewrite(base, out, extra=_extra_channel("/vessel/pose", "json", ("dpfdi.VesselPose", "jsonschema", b"{}"),
                                            [(2**64 - 1, b'{"x":0,"y":0,"psi":0}')] * 3))


CORPUS = (
    Hostile("bomb", bomb, (0, 1), "decompression bomb"),
    Hostile("zero_chunk", zero_chunk, (0, 1), "zero-filled"),
    Hostile("concatenated", concatenated, (0, 1), "another MCAP recording"),
    Hostile("deep_json_unused", deep_json_unused, (0, 1), "", unread="/junk"),
    Hostile("deep_json_wind", deep_json_wind, (2,), "nested too deeply"),
    Hostile("strings_in_thrust", strings_in_thrust, (0, 1), "/thrusters/command"),
    Hostile("pose_1e300", pose_1e300, (0, 1), "physically impossible"),
    Hostile("unknown_encoding_unused", unknown_encoding_unused, (0, 1), "'cbor' has no decoder"),
    Hostile("bad_descriptor_unused", bad_descriptor_unused, (0, 1), "'vision.Detections' (protobuf) cannot be parsed"),
    Hostile("bad_descriptor_wind", bad_descriptor_wind, (2,), "/environment/wind (needed by pipeline osc) could not be "
            "decoded"),
    Hostile("far_future_times", far_future_times, (0, 1), "log time past 2^63"),
)
