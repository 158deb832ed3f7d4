"""Message decoders, keyed by MCAP message encoding: each turns a batch of payloads into a polars frame.

JSON is the contract's encoding and the fast path (one polars call per batch). ROS 2 CDR (`cdr`, from the
`ros2msg` schemas in the file, by mcap-ros2-support) and protobuf (`protobuf`, from the file descriptor sets in
the file, by mcap-protobuf-support) are decoded message by message by those libraries and their messages turned
into rows. Nested messages become dotted columns (`pose.position.x`), arrays list columns. Another encoding is
added by registering `(payloads, schema_name, schema_data, schema_encoding) -> polars.DataFrame` in `DECODERS`
(or a `Decoded`: the frame and the fields left out of it, with why).
"""

from __future__ import annotations

import json
import operator
from collections.abc import Callable, Sequence
from typing import NamedTuple

import polars as pl


class Decoded(NamedTuple):
    """A batch's frame and the fields left out of it, each with why (a shape polars cannot hold as a column)."""

    frame: pl.DataFrame
    left_out: dict[str, str]


Decoder = Callable[[Sequence[bytes], str, bytes, str], "pl.DataFrame | Decoded"]


class DecodeError(ValueError):
    """A payload batch could not be decoded; the caller adds the file and topic."""


class JsonShapes:
    """The polars schema each JSON schema's messages last decoded to, kept for one read of one file: a later batch
    is parsed straight to it (a third of the time of inferring it again), and inferred anew where it does not
    fit (a value of another type, a key it lacks, a nested object, or a layout the key count cannot check)."""

    def __init__(self) -> None:
        self._by_schema: dict[tuple[str, bytes], pl.Schema] = {}

    def get(self, schema_name: str, schema_data: bytes) -> pl.Schema | None:
        return self._by_schema.get((schema_name, schema_data))

    def keep(self, schema_name: str, schema_data: bytes, shape: pl.Schema) -> None:
        if shape and all(dt != pl.Null for dt in shape.values()):
            self._by_schema[(schema_name, schema_data)] = shape


def decode_json(payloads: Sequence[bytes], schema_name: str, schema_data: bytes, schema_encoding: str = "",
                shapes: JsonShapes | None = None) -> pl.DataFrame | Decoded:
    """Decode JSON objects in one polars call (newline-delimited), falling back to per-message parsing
    so that the message at fault can be named. With `shapes`, a batch is parsed to the schema its JSON schema's
    messages decoded to before, where that gives what inferring it would."""
    if not payloads:
        return pl.DataFrame()
    joined = b"\n".join(payloads)
    if joined.count(b"\n") != len(payloads) - 1:
        joined = b"\n".join(p.replace(b"\n", b" ").replace(b"\r", b" ") for p in payloads)
    known = shapes.get(schema_name, schema_data) if shapes is not None else None
    frame = _read_to_shape(joined, known, len(payloads)) if known is not None else None
    if frame is None:
        try:
            frame = pl.read_ndjson(joined, infer_schema_length=None)
        except Exception:
            frame = None
        if frame is not None and frame.height == len(payloads) and shapes is not None:
            shapes.keep(schema_name, schema_data, frame.schema)
    if frame is not None and frame.height == len(payloads):
        return flatten(frame)
    return _decode_each(payloads)


def _read_to_shape(joined: bytes, shape: pl.Schema, rows: int) -> pl.DataFrame | None:
    """The batch of `rows` flat messages parsed to the flat `shape`, its columns those of keys the batch holds; None
    where that might differ from inferring its schema: a nested object (in `shape` or the batch), a key not in
    `shape` (every colon of the batch must end a known key), a colon or brace elsewhere (after white space, in a
    string: not checked, so not taken), a key name needing escapes, or a value `shape` cannot hold (polars raises)."""
    if any(_holds_struct(dt) for dt in shape.values()) or joined.count(b"{") != rows:
        return None
    if any(not n.isascii() or '"' in n or "\\" in n for n in shape.names()):
        return None
    counts = {n: joined.count(b'"' + n.encode() + b'":') for n in shape.names()}
    if sum(counts.values()) != joined.count(b":"):
        return None
    try:
        frame = pl.read_ndjson(joined, schema=shape)
    except Exception:
        return None
    return frame.select([c for c in frame.columns if counts[c]]) if frame.height == rows else None


def _holds_struct(dt: pl.DataType) -> bool:
    while isinstance(dt, (pl.List, pl.Array)):
        dt = dt.inner
    return isinstance(dt, pl.Struct)


def _decode_each(payloads: Sequence[bytes]) -> pl.DataFrame | Decoded:
    """Message by message (the batch's one polars call failed), naming the first message that is not a JSON object;
    a field whose messages disagree on its shape is left out alone."""
    rows = []
    for i, p in enumerate(payloads):
        try:
            obj = json.loads(p)
        except ValueError as err:
            raise DecodeError(f"message {i} of the batch is not valid JSON ({err})") from err
        except RecursionError as err:
            raise DecodeError(f"message {i} of the batch is nested too deeply to decode") from err
        if not isinstance(obj, dict):
            raise DecodeError(f"message {i} of the batch is not a JSON object")
        rows.append(obj)
    try:
        frame = pl.DataFrame(rows, infer_schema_length=None)
    except Exception:  # a field whose messages disagree on its shape: that field alone is left out
        keys = list(dict.fromkeys(k for r in rows for k in r))
        return _decoded([(k, [r.get(k) for r in rows]) for k in keys])
    return flatten(frame)


def flatten(frame: pl.DataFrame) -> pl.DataFrame:
    """Struct columns (nested objects or messages) replaced by one column per leaf, named by its dotted path."""
    while any(isinstance(dt, pl.Struct) for dt in frame.dtypes):
        cols = []
        for name, dt in zip(frame.columns, frame.dtypes, strict=True):
            if isinstance(dt, pl.Struct):
                cols += [pl.col(name).struct.field(f.name).alias(f"{name}.{f.name}") for f in dt.fields]
            else:
                cols.append(pl.col(name))
        frame = frame.select(cols)
    return frame


_MESSAGE_TYPES: dict[tuple[str, str, bytes], Callable[[bytes], object]] = {}  # by (encoding, name, schema data)


def _message_type(message_encoding: str, schema_name: str, schema_data: bytes, schema_encoding: str):
    """The libraries' decode function for one schema (kept: a batch log holds the same schemas again and again)."""
    key = (message_encoding, schema_name, schema_data)
    if key not in _MESSAGE_TYPES:
        from mcap.records import Schema

        if message_encoding == "cdr":
            from mcap_ros2.decoder import DecoderFactory
        else:
            from mcap_protobuf.decoder import DecoderFactory
        schema = Schema(id=1, name=schema_name, encoding=schema_encoding, data=schema_data)
        try:
            fn = DecoderFactory().decoder_for(message_encoding, schema)
        except Exception as err:  # the libraries raise their own kinds for a schema they cannot parse
            raise DecodeError(f"schema {schema_name!r} ({schema_encoding}) cannot be parsed: {err}") from err
        if fn is None:
            raise DecodeError(f"message encoding {message_encoding!r} with schema encoding {schema_encoding!r} "
                              "has no decoder (ROS 2 needs ros2msg schemas, protobuf a file descriptor set)")
        _MESSAGE_TYPES[key] = fn
    return _MESSAGE_TYPES[key]


def schema_problem(message_encoding: str, schema_name: str, schema_data: bytes, schema_encoding: str) -> str | None:
    """Why a channel's messages could not be decoded, found from its encoding and schema alone (for a topic not
    read, whose messages are not decoded): None where its decoder can be built."""
    if message_encoding not in DECODERS:
        return f"message encoding {message_encoding!r} has no decoder (known: {sorted(DECODERS)})"
    if message_encoding in ("cdr", "protobuf"):
        try:
            _message_type(message_encoding, schema_name, schema_data, schema_encoding)
        except DecodeError as err:
            return str(err)
    return None


def _ros2_plain(value):
    """A decoded ROS 2 message as plain dicts and lists (its fields are its __slots__)."""
    slots = getattr(value, "__slots__", None)
    if slots is not None:
        return {k: _ros2_plain(getattr(value, k)) for k in slots}
    if isinstance(value, (list, tuple)):
        return [_ros2_plain(v) for v in value]
    if isinstance(value, (bytes, bytearray)):
        return list(value)
    return value


def _proto_plain(message) -> dict:
    """A protobuf message as plain dicts and lists, every field present (defaults included), enums by number."""
    out = {}
    for field in message.DESCRIPTOR.fields:
        value = getattr(message, field.name)
        if field.message_type is not None and field.message_type.GetOptions().map_entry:
            out[field.name] = [{"key": k, "value": v} for k, v in value.items()]
        elif field.message_type is not None:
            out[field.name] = ([_proto_plain(v) for v in value] if _repeated(field) else _proto_plain(value))
        else:
            out[field.name] = list(value) if _repeated(field) else value
    return out


def _repeated(field) -> bool:
    repeated = getattr(field, "is_repeated", None)  # protobuf 6 and later; `label` before
    return bool(repeated) if repeated is not None else field.label == field.LABEL_REPEATED


def _decode_messages(message_encoding: str, payloads: Sequence[bytes], schema_name: str, schema_data: bytes,
                     schema_encoding: str) -> list:
    fn = _message_type(message_encoding, schema_name, schema_data, schema_encoding)
    out = []
    for i, p in enumerate(payloads):
        try:
            out.append(fn(p))
        except Exception as err:  # a payload the schema does not describe
            raise DecodeError(f"message {i} of the batch does not decode as {schema_name} ({err})") from err
    return out


def _leaf_paths(value, prefix: str = "") -> list[str]:
    """Dotted paths of a decoded ROS 2 message's leaf fields (nested messages walked through their __slots__);
    none for a message without fields."""
    slots = getattr(value, "__slots__", None)
    if slots is None:
        return [prefix] if prefix else []
    return [p for k in slots for p in _leaf_paths(getattr(value, k), f"{prefix}.{k}" if prefix else k)]


def _message_array(values: list) -> bool:
    """Whether a column of decoded values holds byte strings or arrays of messages (a field's type is fixed by
    its schema, so the first row says whether it is an array, and an array's first element what it holds)."""
    if not values or not isinstance(values[0], (list, tuple, bytes, bytearray)):
        return False
    return any(isinstance(v, (bytes, bytearray)) or (len(v) and (hasattr(v[0], "__slots__") or isinstance(
        v[0], (list, tuple, bytes, bytearray)))) for v in values)


def _decoded(fields: list[tuple[str, list]]) -> Decoded:
    """Columns of decoded values, one per field path (arrays of messages as lists of structs, nested arrays as
    nested lists); a field polars cannot hold (mixed nesting) is left out and named, the others kept."""
    columns, left_out = [], {}
    for path, values in fields:
        if _message_array(values):
            values = [_ros2_plain(v) for v in values]
        try:
            column = pl.Series(path, values, strict=False)
        except Exception as err:  # polars' own kinds of error, by shape
            left_out[path] = f"cannot become a column ({type(err).__name__}: {str(err).splitlines()[0]})"
            continue
        if column.dtype == pl.Object:  # Python objects, not data: its messages disagree on its shape
            left_out[path] = "holds values of different shapes in different messages (a number, a table, a list)"
            continue
        columns.append(column)
    return Decoded(flatten(pl.DataFrame(columns)), left_out)


def decode_cdr(payloads: Sequence[bytes], schema_name: str, schema_data: bytes, schema_encoding: str = ""
               ) -> pl.DataFrame | Decoded:
    """ROS 2 CDR by mcap-ros2-support, then every leaf taken by one attrgetter call per message (nested messages
    become dotted columns without building a dict per message; arrays of messages become lists of structs)."""
    if not payloads:
        return pl.DataFrame()
    msgs = _decode_messages("cdr", payloads, schema_name, schema_data, schema_encoding)
    paths = _leaf_paths(msgs[0])
    if not paths:  # an empty message (std_msgs/Empty): its messages have times, no fields
        return pl.DataFrame()
    get = operator.attrgetter(*paths)
    rows = [get(m) for m in msgs] if len(paths) > 1 else [(get(m),) for m in msgs]
    columns = zip(*rows, strict=True)  # every row has a value for every path
    return _decoded([(p, list(v)) for p, v in zip(paths, columns, strict=True)])


def decode_protobuf(payloads: Sequence[bytes], schema_name: str, schema_data: bytes, schema_encoding: str = ""
                    ) -> pl.DataFrame:
    """Protobuf by mcap-protobuf-support's message classes, each message as plain dicts, nested fields dotted."""
    if not payloads:
        return pl.DataFrame()
    msgs = _decode_messages("protobuf", payloads, schema_name, schema_data, schema_encoding)
    try:
        return flatten(pl.DataFrame([_proto_plain(m) for m in msgs], infer_schema_length=None))
    except Exception as err:  # a shape polars cannot hold
        raise DecodeError(f"messages of {schema_name} cannot become columns ({type(err).__name__}: {err})") from err


DECODERS: dict[str, Decoder] = {"json": decode_json, "cdr": decode_cdr, "protobuf": decode_protobuf}
