"""Real logger shapes: the same voyage as ROS 2 CDR and as protobuf, with nested fields mapped by their dotted
paths, gives the verdict of the contract-style log; the decoders name what they cannot decode."""

from dataclasses import replace

import pytest

from dpfdi_batch.errors import DpfdiError
from dpfdi_batch.logio import read_log
from dpfdi_batch.logio.decoders import DECODERS, DecodeError
from dpfdi_batch.runner import analyze_file

from ..conftest import ROOT, sample_path
from ..loggers import PIPELINE, protobuf_shape, ros2_shape

SHAPES = {"ros2": ros2_shape, "protobuf": protobuf_shape}


def _verdict(summary: dict) -> list[tuple]:
    return [(e["detected_at_s"], e["ended_at_s"], e["group"], e["thruster"], e["effectiveness"])
            for e in summary["episodes"]]


@pytest.fixture(scope="module")
def contract(tmp_path_factory):
    out = tmp_path_factory.mktemp("contract")
    return analyze_file(sample_path("stern1_total"), out, report=False, annotated=False).summary


def test_foxglove_protobuf_schemas_get_the_verdict_of_the_contract_log(contract, tmp_path):
    from ..loggers import foxglove_shape

    log = foxglove_shape(sample_path("stern1_total"), tmp_path / "foxglove.mcap")
    raw = read_log(log)
    assert {raw.topics[t].schema_name for t in ("/gnss/location", "/vessel/pose_in_map", "/vessel/odometry")} == {
        "foxglove.LocationFix", "foxglove.PoseInFrame", "foxglove.Odometry"}
    fix, odo = raw.topics["/gnss/location"].frame, raw.topics["/vessel/odometry"].frame
    # fully populated messages decode whole: repeated numbers as lists, an array of key-value messages as a list of
    # structs, nested messages as dotted columns
    assert fix["position_covariance"].list.len().unique().to_list() == [9]
    assert fix["metadata"][0].to_list() == [{"key": "fix_type", "value": "rtk_fixed"},
                                            {"key": "satellites", "value": "14"}]
    assert {"velocity.x", "color.a", "altitude", "position_covariance_type"} <= set(fix.columns)
    assert odo["pose_covariance"].list.len().unique().to_list() == [36]
    assert {"pose.orientation.w", "linear_velocity.z", "body_frame_id"} <= set(odo.columns)
    from dpfdi_batch.ingest.fieldpath import with_paths

    sats = with_paths(raw.topics["/gnss/location"], ["metadata[key=satellites].value"], "fix")  # a protobuf array
    assert sats.count == raw.topics["/gnss/location"].count and set(sats.frame["metadata[key=satellites].value"]) == {
        "14"}
    mapping = ROOT / "pipelines" / "loggers" / "foxglove_protobuf.toml"
    summary = analyze_file(log, tmp_path / "out", pipeline=mapping, report=False, annotated=False).summary
    ours, theirs = summary["episodes"], contract["episodes"]
    assert [(e["group"], e["thruster"]) for e in ours] == [(e["group"], e["thruster"]) for e in theirs]
    # positions went through degrees and back (WGS-84): the same verdict, to within a sample and a grid step
    for a, b in zip(ours, theirs, strict=True):
        assert abs(a["detected_at_s"] - b["detected_at_s"]) <= 1.0
        assert abs(a["effectiveness"] - b["effectiveness"]) < 0.05
    assert summary["threshold"]["delta"] == pytest.approx(contract["threshold"]["delta"], rel=0.02)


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
    from ..loggers import ROS2_WIND

    with pytest.raises(DecodeError, match="message 1 of the batch does not decode as dpfdi_msgs/msg/Wind"):
        DECODERS["cdr"]([b"\x00\x01\x00\x00" + bytes(16), b"\x00"], "dpfdi_msgs/msg/Wind", ROS2_WIND.encode(),
                        "ros2msg")


def test_an_unparsable_schema_is_named():
    with pytest.raises(DecodeError, match="cannot be parsed"):
        DECODERS["protobuf"]([b"\x08\x01"], "nope.Missing", b"not a descriptor set", "protobuf")


def test_ros2_standard_messages_in_rep103_frames_get_the_same_verdict(contract, tmp_path):
    """ENU map pose with a quaternion, FLU twist and an ENU wind vector, mapped by the shipped pipeline file:
    the frames are converted to NED, so the verdict is the contract log's (to rounding of the conversions)."""
    from ..conftest import ROOT
    from ..loggers import ros2_standard_shape

    log = ros2_standard_shape(sample_path("stern1_total"), tmp_path / "stern1_ros2_standard.mcap")
    _same_verdict(log, ROOT / "pipelines" / "loggers" / "ros2_standard.toml", contract, tmp_path, 1.0, 0.02)


def _same_verdict(log, pipe, contract: dict, tmp_path, seconds: float, effectiveness: float) -> dict:
    """The log analysed with `pipe` has the contract log's episodes: same thruster or group, detection within
    `seconds`, effectiveness within `effectiveness` (the frame conversions round)."""
    summary = analyze_file(log, tmp_path / "out", pipeline=pipe, report=False, annotated=False).summary
    got, want = summary["episodes"], contract["episodes"]
    assert len(got) == len(want) >= 1
    for g, w in zip(got, want, strict=True):
        assert abs(g["detected_at_s"] - w["detected_at_s"]) <= seconds
        assert (g["group"], g["thruster"]) == (w["group"], w["thruster"])
        assert abs(g["effectiveness"] - w["effectiveness"]) <= effectiveness
    return summary


@pytest.mark.parametrize("frame, x, y", [("ned", -3.0, -4.0), ("enu", -4.0, -3.0), ("frd", -3.0, -4.0),
                                         ("flu", -3.0, 4.0)])
def test_a_wind_vector_in_any_frame_gives_its_speed_and_where_it_comes_from(frame, x, y):
    """Air moving towards (north, east) = (-3, -4) (or forward/starboard on the hull) comes from 53.13 deg."""
    import numpy as np
    import polars as pl

    from dpfdi_batch.ingest.conventions import FROM, SPEED, apply_conventions
    from dpfdi_batch.ingest.pipeline import load_pipeline
    from dpfdi_batch.logio.reader import RawLog, TopicData

    from ..conftest import ROOT

    pipe = load_pipeline(ROOT / "pipelines" / "loggers" / "ros2_standard.toml")
    pipe = replace(pipe, wind=replace(pipe.wind, frame=frame))
    td = TopicData("/wind", "geometry_msgs/msg/Vector3Stamped", "cdr", np.array([0]),
                   pl.DataFrame({"vector.x": [x], "vector.y": [y]}))
    raw, mapped = apply_conventions(RawLog(ROOT / "x.mcap", {"/wind": td}, {}, {}), pipe)
    frame_out = raw.topics["/wind"].frame
    assert mapped.wind.speed == SPEED and mapped.wind.angle == FROM
    assert frame_out[SPEED][0] == pytest.approx(5.0)
    assert np.rad2deg(frame_out[FROM][0]) == pytest.approx(53.130102, abs=1e-5)
    assert mapped.wind.reference == ("true" if frame in ("ned", "enu") else "relative")


@pytest.mark.parametrize("unit", ["percent", "percent_rpm"])
def test_a_dp_datastream_with_one_topic_for_every_thruster_gets_the_same_verdict(unit, contract, tmp_path):
    """Thrust keyed by thruster number in percent (of the rating, or of full rpm: thrust as n|n|), heading in
    degrees, the relative wind off the bow: mapped by the shipped pipeline file, the verdict is the contract log's."""
    from dpfdi_batch.model.vessel import load_vessel
    from dpfdi_batch.resources import default_vessel_path

    from ..conftest import ROOT
    from ..loggers import datastream_shape

    log = datastream_shape(sample_path("stern1_total"), tmp_path / "stern1_stream.mcap",
                           load_vessel(default_vessel_path()), rpm=unit == "percent_rpm")
    pipe = tmp_path / "stream.toml"
    text = (ROOT / "pipelines" / "loggers" / "dp_datastream.toml").read_text()
    pipe.write_text(text.replace('unit = "percent"', f'unit = "{unit}"'))
    _same_verdict(log, pipe, contract, tmp_path, 2.0, 0.05)
    if unit == "percent":  # the export's JSON array of objects, reached by a field's value
        from dpfdi_batch.ingest.fieldpath import with_paths

        position = read_log(log, {"/dp/position"}).topics["/dp/position"]
        dgps = with_paths(position, ["RefSystems[Name=DGPS1].Weight", "RefSystems[Name=DGPS1].Used"], "p")
        assert dgps.count == position.count
        assert set(dgps.frame["RefSystems[Name=DGPS1].Weight"]) == {0.6}
        assert set(dgps.frame["RefSystems[Name=DGPS1].Used"]) == {True}


def test_thrust_in_percent_of_rpm_or_pitch_goes_as_n_abs_n():
    from dpfdi_batch.units import command_to_newton

    assert command_to_newton([50.0, -50.0, 100.0], "percent_rpm", 200e3).tolist() == [50e3, -50e3, 200e3]
    assert command_to_newton([50.0], "percent", 200e3).tolist() == [100e3]
    assert command_to_newton([1.5], "kN", 200e3).tolist() == [1500.0]


def test_a_keyed_thrust_table_must_name_thrusters(tmp_path):
    from dpfdi_batch.errors import PipelineFileError
    from dpfdi_batch.ingest.pipeline import load_pipeline

    from ..conftest import ROOT

    text = (ROOT / "pipelines" / "loggers" / "dp_datastream.toml").read_text()
    bad = tmp_path / "bad.toml"
    head, table = text.split("\n[thrust.keys]")
    bad.write_text(head + "\n[wind]" + table.split("\n[wind]")[1])  # the keys table left out
    with pytest.raises(PipelineFileError, match=r"thrust\.keys must be a table"):
        load_pipeline(bad)


def test_every_topic_a_pipeline_cannot_use_is_named_at_once(tmp_path):
    from dpfdi_batch.errors import LogReadError
    from dpfdi_batch.runner import load_voyage

    from ..conftest import ROOT

    log = ros2_shape(sample_path("bow1_total"), tmp_path / "bow1_ros2.mcap")  # its topics are /nav/..., /env/wind
    with pytest.raises(LogReadError, match=r"2 topics that pipeline ros2-standard needs cannot be used: "
                                           r"/map/pose \(missing\); /wind \(missing\)\. The log has: /dp/thrust"):
        load_voyage(log, None, ROOT / "pipelines" / "loggers" / "ros2_standard.toml")


def test_nmea_sentences_get_the_same_verdict_and_a_bad_checksum_is_counted(contract, tmp_path):
    """GGA, HDT and MWV sentences in one string field, mapped by the shipped pipeline file: the verdict is the
    contract log's (to the sentences' rounding); the GGA sentences with a damaged checksum are named."""
    from ..conftest import ROOT
    from ..loggers import nmea_shape

    log = nmea_shape(sample_path("stern1_total"), tmp_path / "stern1_nmea.mcap")
    pipe = ROOT / "pipelines" / "loggers" / "nmea_bridge.toml"
    summary = _same_verdict(log, pipe, contract, tmp_path, 2.0, 0.05)
    assert any("/nmea: 540 GGA/GNS sentences with a bad checksum" in w for w in summary["warnings"])


def test_nmea_checksums_fix_quality_and_units():
    import polars as pl

    from dpfdi_batch.ingest import nmea

    s = pl.Series(["$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47",
                   "$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*48",  # bad checksum
                   "$GPGGA,123520,4807.038,S,01131.000,W,0,08,0.9,545.4,M,46.9,M,,",  # no fix
                   "$HEHDT,274.07,T*19", "$HETHS,10.5,V", "$WIMWV,214.8,R,10.0,N,A*1B", "$WIMWV,30.0,T,5.0,M,A",
                   None, "garbage"])
    assert nmea.checksum_ok(s).tolist() == [True, False, True, True, True, False, True, True, True]
    pos, rows, left = nmea.position(s)
    assert pos.rows() == [(pytest.approx(48.1173), pytest.approx(11.516667, abs=1e-6))] and left == 2
    assert rows.tolist() == [True] + [False] * 8
    hd, _rows, left = nmea.heading(s)
    assert hd["heading_deg"].to_list() == [274.07] and left == 1  # THS mode V: invalid
    wind, _rows, left = nmea.wind(s, "true")
    assert wind.rows() == [(30.0, 5.0)] and left == 1  # the relative one has a bad checksum (*1B)


def test_an_azimuths_logged_angle_is_used(contract, tmp_path):
    """The contract's optional `angle`: main_port declared an azimuth and logged pointing aft (pi) with its thrust
    negated is the same force, so the verdict is the contract log's; the same log read with main_port fixed
    (its angle ignored, as for any thruster not of kind azimuth) is another vessel and does not match."""
    import json as _json
    import math

    from ..conftest import ROOT
    from ..hostile import rewrite

    text = (ROOT / "pipelines" / "vessels" / "osv83.toml").read_text()
    blocks = text.split("[[thrusters]]")
    blocks = [b.replace('kind = "main"', 'kind = "azimuth"') if 'name = "main_port"' in b else b for b in blocks]
    azimuth = tmp_path / "osv83_azimuth.toml"
    azimuth.write_text("[[thrusters]]".join(blocks))
    assert 'kind = "azimuth"' in azimuth.read_text()

    def turned(topic, _i, data):
        if topic != "/thrusters/command":
            return data
        d = _json.loads(data)
        d["thrust"][4] = -d["thrust"][4]
        d["angle"] = [None, None, None, None, math.pi, None]
        return _json.dumps(d).encode()

    log = tmp_path / "stern1_turned.mcap"
    rewrite(sample_path("stern1_total"), log, turned)
    same = analyze_file(log, tmp_path / "az", vessel_path=azimuth, report=False, annotated=False).summary
    assert _verdict(same) == _verdict(contract)
    assert same["threshold"]["delta"] == pytest.approx(contract["threshold"]["delta"], rel=1e-6)  # the same forces
    fixed = analyze_file(log, tmp_path / "fixed", report=False, annotated=False).summary  # the attached vessel file
    assert abs(fixed["threshold"]["delta"] / contract["threshold"]["delta"] - 1.0) > 0.05  # main_port reversed


@pytest.fixture(scope="module")
def arrays_log(tmp_path_factory):
    from ..loggers import arrays_shape

    return arrays_shape(sample_path("stern1_total"), tmp_path_factory.mktemp("arrays") / "arrays.mcap")


def test_array_elements_mapped_by_index_get_the_same_verdict(arrays_log, contract, tmp_path):
    from ..loggers import ARRAY_PIPELINE

    mapping = tmp_path / "arrays.toml"
    mapping.write_text(ARRAY_PIPELINE)
    summary = analyze_file(arrays_log, tmp_path / "out", pipeline=mapping, report=False, annotated=False).summary
    assert contract["episodes"] and _verdict(summary) == _verdict(contract)
    # the grid starts at each log's first message, which the copy does not share with the original
    assert summary["threshold"]["delta"] == pytest.approx(contract["threshold"]["delta"], rel=0.01)


@pytest.mark.parametrize("old, new, words", [
    ('field = "rpy[2]"', 'field = "rpy"', "is an array (List(Float64)), where one number is meant: map one element"),
    ('north = "xyz[0]"', 'north = "xyz[7]"', "has at most 3 entries, so it has no element [7]"),
    ('speed = "speed"', 'speed = "speed[0]"', "field 'speed' is Float64, not an array: map it as 'speed'"),
    ('field = "thrust"', 'field = "thrust[0]"', "not an array of thrusts"),
])
def test_a_scalar_mapped_as_an_array_or_the_reverse_says_how_to_map_it(arrays_log, tmp_path, old, new, words):
    from ..loggers import ARRAY_PIPELINE

    mapping = tmp_path / "arrays.toml"
    mapping.write_text(ARRAY_PIPELINE.replace(old, new))
    with pytest.raises(DpfdiError) as err:
        analyze_file(arrays_log, tmp_path / "out", pipeline=mapping, report=False, annotated=False)
    assert words in str(err.value) and str(arrays_log) in str(err.value)


@pytest.fixture(scope="module")
def rosbag(tmp_path_factory):
    """stern1_total as a rosbag2 recording of a ROS vessel stack (tests/rosbag.py)."""
    from ..rosbag import ros2_bag

    return ros2_bag(sample_path("stern1_total"), tmp_path_factory.mktemp("rosbag") / "stern1_bag.mcap")


def test_every_topic_of_a_ros2_bag_decodes_arrays_of_messages_as_lists_of_structs(rosbag):
    import polars as pl

    raw = read_log(rosbag)
    assert raw.undecodable == {} and raw.warnings == ()
    assert set(raw.topics) == {"/odom", "/tf", "/tf_static", "/imu/data", "/gnss/fix", "/parameter_events",
                               "/rosout", "/diagnostics", "/heartbeat", "/dp/thrust", "/wind"}
    assert raw.topics["/heartbeat"].count == raw.topics["/rosout"].count and not raw.topics["/heartbeat"].frame.width
    dim = raw.topics["/dp/thrust"].frame["layout.dim"]
    assert dim.dtype == pl.List(pl.Struct({"label": pl.String, "size": pl.Int64, "stride": pl.Int64}))
    assert dim[0].to_list() == [{"label": "thrusters", "size": 6, "stride": 6}]
    status = raw.topics["/diagnostics"].frame["status"][0].to_list()  # an array of messages holding an array
    assert status[0]["values"] == [{"key": "satellites", "value": "12"}, {"key": "hdop", "value": "0.8"}]
    assert raw.topics["/gnss/fix"].frame["position_covariance"].list.len().unique().to_list() == [9]
    assert raw.topics["/parameter_events"].frame["new_parameters"][0][0]["value"]["byte_array_value"] == [1, 2]


def test_a_ros2_bag_is_inspected_topic_by_topic(rosbag):
    from dpfdi_batch.inspection import describe

    text = describe(rosbag, None, str(ROOT / "pipelines" / "loggers" / "ros2_odometry.toml"))
    for topic in ("/tf_static", "/parameter_events", "/rosout", "/diagnostics", "/imu/data", "/gnss/fix"):
        assert f"\n  {topic} " in text
    assert "not decoded" not in text and "cannot be analysed" not in text
    # an array of messages: its fields by their element paths, with the first element's values
    assert "transforms (array of messages, 2 in the first message; [i] from 0, or [field=value])" in text
    assert "transforms[i].child_frame_id (String) = 'azimuth_1'" in text
    assert "status[i].values[i].key (String) = 'satellites'" in text


@pytest.mark.parametrize("mapping", ["ros2_odometry", "ros2_tf", "ros2_navsatfix"])
def test_a_ros2_bag_gets_the_verdict_of_the_contract_log(rosbag, contract, tmp_path, mapping):
    """Odometry (ENU pose with a quaternion, FLU twist), or the pose from the TF tree by the hull's child frame
    among other frames' transforms and messages without it: the contract log's verdict, with the bag's other
    topics never decoded."""
    summary = _same_verdict(rosbag, ROOT / "pipelines" / "loggers" / f"{mapping}.toml", contract, tmp_path, 1.0, 0.02)
    assert summary["pipeline"] == mapping.replace("_", "-")


def test_a_field_of_an_array_of_messages_by_index_or_by_a_fields_value(rosbag):
    from dpfdi_batch.ingest.fieldpath import with_paths

    raw = read_log(rosbag, {"/tf"})  # the others counted, not decoded (a broken one: tests/hostile.py)
    assert set(raw.topics) == {"/tf"} and raw.skipped["/rosout"].count == raw.skipped["/diagnostics"].count > 0
    assert raw.skipped["/odom"].schema_name == "nav_msgs/msg/Odometry" and raw.undecodable == {}
    td = raw.topics["/tf"]
    n = td.count
    by_index = with_paths(td, ["transforms[0].child_frame_id", "transforms[1].transform.translation.x"], "t")
    assert by_index.count == n and set(by_index.frame["transforms[0].child_frame_id"]) == {
        "base_link", "azimuth_1", "odom"}
    assert by_index.frame["transforms[1].transform.translation.x"].null_count() > 0  # map -> odom is alone
    mine = with_paths(td, ["transforms[child_frame_id=base_link].transform.rotation.w"], "t")
    assert mine.count == n - int(round(n / 11))  # every eleventh message is map -> odom alone
    assert mine.frame["transforms[child_frame_id=base_link].transform.rotation.w"].null_count() == 0
    with pytest.raises(DpfdiError, match=r"t: no message has an element \[child_frame_id=hull\]"):
        with_paths(td, ["transforms[child_frame_id=hull].transform.rotation.w"], "t")
    diagnostics = read_log(rosbag, {"/diagnostics"}).topics["/diagnostics"]
    nested = with_paths(diagnostics, ["status[0].values[key='hdop'].value"], "d")  # an array inside an array
    assert nested.frame["status[0].values[key='hdop'].value"].unique().to_list() == ["0.8"]
    with pytest.raises(DpfdiError, match=r"different elements"):
        with_paths(td, ["transforms[child_frame_id=base_link].transform.rotation.w",
                        "transforms[child_frame_id=odom].transform.rotation.w"], "t")


def test_a_logger_in_other_names_and_units_with_a_hull_anemometer_gets_the_same_verdict(contract, tmp_path):
    """The example mapping: kN, degrees, knots, the relative wind off the bow; velocity derived from the pose, so
    the detection may come a window step later than with the logged velocity."""
    from ..loggers import kongsberg_like_shape

    log = kongsberg_like_shape(sample_path("stern1_total"), tmp_path / "stern1_kongsberg_like.mcap")
    summary = _same_verdict(log, ROOT / "pipelines" / "loggers" / "example_kongsberg_like.toml", contract, tmp_path,
                            15.0, 0.1)
    assert summary["velocity_source"].startswith("derived")
