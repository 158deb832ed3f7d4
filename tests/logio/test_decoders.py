"""The JSON decoder's reuse of a batch's schema for the next batch: the same frame as inferring it anew."""

from __future__ import annotations

import json

import numpy as np
import polars as pl
import pytest
from polars.testing import assert_frame_equal

from dpfdi_batch.logio import decoders, reader
from dpfdi_batch.logio.decoders import JsonShapes, decode_json
from dpfdi_batch.logio.reader import read_log
from dpfdi_batch.logio.writer import McapContent, TopicSeries, write_mcap


def _batch(rows: list[dict], sep: str = ":") -> list[bytes]:
    return [json.dumps(r, separators=(",", sep)).encode() for r in rows]


FIRST = [{"x": 1.5, "y": -2.0, "thrust": [1.0, None]}, {"x": 0.25, "y": 3.0, "thrust": [2.0, 3.0]}]
LATER = {
    "same keys": [{"x": 2.5, "y": 1.0, "thrust": [4.0, 5.0]}],
    "a key it never had": [{"x": 2.5, "y": 1.0, "thrust": [4.0, 5.0], "angle": [0.1, None]}],
    "a key missing": [{"x": 2.5, "thrust": [4.0, 5.0]}],
    "another type": [{"x": "fault", "y": 1.0, "thrust": [4.0, 5.0]}],
    "a nested object": [{"x": 2.5, "y": 1.0, "thrust": [4.0, 5.0], "pose": {"z": 1.0}}],
    "a string with a colon": [{"x": 2.5, "y": 1.0, "thrust": [4.0, 5.0], "note": "12:30"}],
    "an object for a known key, of known keys": [{"x": {"y": 1.0}, "y": 1.0, "thrust": [4.0, 5.0]}],
    "a list of objects for a known key": [{"x": 2.5, "y": 1.0, "thrust": [{"x": 4.0}, {"y": 5.0}]}],
}


@pytest.mark.parametrize("case", sorted(LATER))
@pytest.mark.parametrize("sep", [":", " : "])
def test_a_later_batch_decodes_as_when_inferred_alone(case, sep):
    shapes = JsonShapes()
    decode_json(_batch(FIRST), "dpfdi.Pose", b"{}", "jsonschema", shapes=shapes)
    assert shapes.get("dpfdi.Pose", b"{}") is not None
    later = _batch(LATER[case] * 3, sep)
    reused = decode_json(later, "dpfdi.Pose", b"{}", "jsonschema", shapes=shapes)
    alone = decode_json(later, "dpfdi.Pose", b"{}", "jsonschema")
    assert_frame_equal(reused, alone)


NESTED_FIRST = [{"x": 1.5, "pose": {"z": 1.0, "w": 2.0}}, {"x": 0.5, "pose": {"z": 3.0, "w": 4.0}}]
NESTED_LATER = {
    "a nested key missing": [{"x": 2.5, "pose": {"z": 1.0}}],
    "a nested key named as a top one": [{"x": 2.5, "pose": {"z": 1.0, "w": 2.0, "x": 4.0}}],
    "the same nested keys": [{"x": 2.5, "pose": {"z": 1.0, "w": 2.0}}],
}


@pytest.mark.parametrize("case", sorted(NESTED_LATER))
def test_a_later_batch_of_nested_objects_decodes_as_when_inferred_alone(case):
    shapes = JsonShapes()
    decode_json(_batch(NESTED_FIRST), "s", b"", shapes=shapes)
    later = _batch(NESTED_LATER[case] * 2)
    assert_frame_equal(decode_json(later, "s", b"", shapes=shapes), decode_json(later, "s", b""))


def test_a_batch_of_the_known_keys_is_parsed_to_the_kept_schema():
    """Where the keys are the known ones, the later batch takes the first batch's dtypes (floats stay floats),
    which is what concatenating the batches gives either way."""
    shapes = JsonShapes()
    decode_json(_batch(FIRST), "s", b"", shapes=shapes)
    frame = decode_json(_batch([{"x": 2, "y": 1, "thrust": [4, 5]}]), "s", b"", shapes=shapes)
    assert frame.schema == pl.Schema({"x": pl.Float64, "y": pl.Float64, "thrust": pl.List(pl.Float64)})
    assert frame.to_dicts() == [{"x": 2.0, "y": 1.0, "thrust": [4.0, 5.0]}]


def test_a_schema_with_only_nulls_is_not_kept():
    shapes = JsonShapes()
    decode_json(_batch([{"x": None}]), "s", b"", shapes=shapes)
    assert shapes.get("s", b"") is None


def test_a_topic_read_in_batches_equals_it_read_with_each_batch_inferred(tmp_path, monkeypatch):
    """A JSON topic whose messages gain a key, lose one, turn integer and carry a string partway through, read in
    batches of 7: each later batch parsed to the kept schema where it fits gives the frame of inferring each
    batch's schema anew."""
    rows = ([FIRST[i % 2] for i in range(20)] + LATER["a key it never had"] * 9 + LATER["a key missing"] * 8
            + [{"x": 2, "y": 1, "thrust": [4, 5]}] * 10 + LATER["another type"] * 3 + FIRST * 5)
    log = tmp_path / "shapes.mcap"
    write_mcap(log, McapContent([TopicSeries("/odd", "dpfdi.Odd", np.arange(len(rows)) * 100_000_000 + 1,
                                             _batch(rows), b"{}")]))
    monkeypatch.setattr(reader, "BATCH", 7)
    parsed = []
    to_shape = decoders._read_to_shape
    monkeypatch.setattr(decoders, "_read_to_shape", lambda *a: parsed.append(to_shape(*a)) or parsed[-1])
    kept = read_log(log).topics["/odd"].frame
    assert sum(p is not None for p in parsed) >= 4 and any(p is None for p in parsed)  # both paths taken
    monkeypatch.setattr(JsonShapes, "get", lambda self, name, data: None)
    inferred = read_log(log).topics["/odd"].frame
    assert_frame_equal(kept, inferred)
    assert kept.height == len(rows) and "angle" in kept.columns
