"""Real logger shapes: the same voyage as ROS 2 CDR and as protobuf, with nested fields mapped by their dotted
paths, gives the verdict of the contract-style log; the decoders name what they cannot decode."""

import pytest

from dpfdi_batch.logio import read_log
from dpfdi_batch.logio.decoders import DECODERS, DecodeError
from dpfdi_batch.runner import analyze_file

from .conftest import sample_path
from .loggers import PIPELINE, protobuf_shape, ros2_shape

SHAPES = {"ros2": ros2_shape, "protobuf": protobuf_shape}


def _verdict(summary: dict) -> list[tuple]:
    return [(e["detected_at_s"], e["ended_at_s"], e["group"], e["thruster"], e["effectiveness"])
            for e in summary["episodes"]]


@pytest.fixture(scope="module")
def contract(tmp_path_factory):
    out = tmp_path_factory.mktemp("contract")
    return analyze_file(sample_path("stern1_total"), out, report=False, annotated=False).summary


@pytest.mark.parametrize("shape", sorted(SHAPES))
def test_the_same_voyage_in_another_encoding_gets_the_same_verdict(shape, contract, tmp_path):
    log = SHAPES[shape](sample_path("stern1_total"), tmp_path / f"stern1_{shape}.mcap")
    pipe = tmp_path / f"{shape}.toml"
    pipe.write_text(PIPELINE.format(name=shape))
    raw = read_log(log)
    pose_fields = set(raw.topics["/nav/pose"].frame.columns)
    assert {"pose.position.x", "pose.position.y"} <= pose_fields  # nested messages as dotted columns
    assert shape != "ros2" or {"header.stamp.sec", "header.frame_id", "pose.orientation.w"} <= pose_fields
    assert "twist.angular.z" in raw.topics["/nav/twist"].frame.columns
    summary = analyze_file(log, tmp_path / "out", pipeline=pipe, report=False).summary
    assert contract["episodes"] and _verdict(summary) == _verdict(contract)
    assert summary["pipeline"] == shape


def test_a_payload_that_does_not_match_its_schema_is_named():
    from .loggers import ROS2_WIND

    with pytest.raises(DecodeError, match="message 1 of the batch does not decode as dpfdi_msgs/msg/Wind"):
        DECODERS["cdr"]([b"\x00\x01\x00\x00" + bytes(16), b"\x00"], "dpfdi_msgs/msg/Wind", ROS2_WIND.encode(),
                        "ros2msg")


def test_an_unparsable_schema_is_named():
    with pytest.raises(DecodeError, match="cannot be parsed"):
        DECODERS["protobuf"]([b"\x08\x01"], "nope.Missing", b"not a descriptor set", "protobuf")
