"""Message decoders, keyed by MCAP message encoding: each turns a batch of payloads into a polars frame.

JSON is the contract's encoding. A protobuf or ros2msg decoder is added by registering a function
`(payloads, schema_name, schema_data) -> polars.DataFrame` under its encoding name in `DECODERS`.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence

import polars as pl

Decoder = Callable[[Sequence[bytes], str, bytes], pl.DataFrame]


class DecodeError(ValueError):
    """A payload batch could not be decoded; the caller adds the file and topic."""


def decode_json(payloads: Sequence[bytes], schema_name: str, schema_data: bytes) -> pl.DataFrame:
    """Decode JSON objects in one polars call (newline-delimited), falling back to per-message parsing
    so that the message at fault can be named."""
    if not payloads:
        return pl.DataFrame()
    joined = b"\n".join(payloads)
    if joined.count(b"\n") != len(payloads) - 1:
        joined = b"\n".join(p.replace(b"\n", b" ").replace(b"\r", b" ") for p in payloads)
    try:
        frame = pl.read_ndjson(joined, infer_schema_length=None)
    except Exception:
        frame = None
    if frame is None or frame.height != len(payloads):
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
        frame = pl.DataFrame(rows, infer_schema_length=None)
    return frame


DECODERS: dict[str, Decoder] = {"json": decode_json}
