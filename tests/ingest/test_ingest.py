"""From raw logs to the resampled voyage frame: both styles, mapped loggers and bad input."""

import json

import numpy as np
import pytest

from dpfdi_batch.errors import LogReadError, PipelineFileError
from dpfdi_batch.ingest import build_voyage, load_pipeline
from dpfdi_batch.ingest.pipeline import parse_pipeline
from dpfdi_batch.logio import read_log
from dpfdi_batch.logio.writer import McapContent, TopicSeries, json_payloads, write_mcap
from dpfdi_batch.model.vessel import load_vessel
from dpfdi_batch.processing import PROCESSING
from dpfdi_batch.resources import data_dir

from ..conftest import make_log, sample_path
from ..logio.test_reader import _write_raw

SCENARIO = {"scenario": {"name": "twin", "duration_s": 900.0, "seed": 21},
            "wind": {"speed_mps": 12.0, "from_deg": 50.0},
            "setpoints": [{"t_s": 300.0, "x_m": 5.0, "y_m": -3.0, "psi_deg": 10.0}]}


def test_both_styles_of_one_run_resample_to_the_same_trajectory(tmp_path, vessel):
    osc = build_voyage(read_log(make_log(tmp_path / "osc.mcap", "osc", **SCENARIO)), vessel)
    ves = build_voyage(read_log(make_log(tmp_path / "ves.mcap", "vessel", **SCENARIO)), vessel)
    assert osc.pipeline == "osc" and ves.pipeline == "vessel"
    assert ves.velocity_source == "derived from pose"
    ok = osc.valid & ves.valid
    assert ok.mean() > 0.99
    # position and heading within the measurement noise (GNSS 0.15 m, sampled at different instants)
    d = np.hypot(osc.eta[ok, 0] - ves.eta[ok, 0], osc.eta[ok, 1] - ves.eta[ok, 1])
    assert np.sqrt(np.mean(d**2)) < 0.5
    dpsi = np.rad2deg(np.angle(np.exp(1j * (osc.eta[ok, 2] - ves.eta[ok, 2]))))
    assert np.sqrt(np.mean(dpsi**2)) < 0.2
    # the setpoint change really moved the vessel, so the agreement is not trivial
    assert np.abs(osc.eta[ok, 0]).max() > 3.0
    # derived velocity agrees with the logged one
    du = ves.nu[ok, :2] - osc.nu[ok, :2]
    assert np.sqrt(np.mean(du**2)) < 0.05
    # thrust: percent of max_thrust_n back to newtons (1 Hz vs 2 Hz hold, so compare means)
    np.testing.assert_allclose(ves.thrust[ok].mean(0), osc.thrust[ok].mean(0), rtol=0.05, atol=300)
    # relative wind at the anemometer back to true wind in the earth frame
    np.testing.assert_allclose(ves.wind_ne[ok].mean(0), osc.wind_ne[ok].mean(0), atol=0.3)


def test_grid_and_units(vessel):
    voy = build_voyage(read_log(sample_path("fault_free")), vessel)
    assert voy.rate_hz == 2.0
    assert np.allclose(np.diff(voy.t_s), 0.5)
    assert voy.start_ns == read_log(sample_path("fault_free")).start_ns
    assert np.all(np.abs(voy.eta[voy.valid, 2]) <= np.pi)
    assert {"x_m", "psi_rad", "u_mps", "r_radps", "wind_speed_mps", "thrust_bow1_n", "valid"} <= set(voy.frame.columns)


def _log_without(path, drop):
    full = read_log(sample_path("bow1_total"))
    series = []
    for topic, td in full.topics.items():
        if topic in drop:
            continue
        payloads = [json.dumps(r).encode() for r in td.frame.to_dicts()]
        series.append(TopicSeries(topic, td.schema_name, td.log_time_ns, payloads))
    write_mcap(path, McapContent(series))
    return path


def test_missing_topic_says_which_and_what_the_log_has(tmp_path, vessel):
    p = _log_without(tmp_path / "nowind.mcap", {"/environment/wind"})
    with pytest.raises(LogReadError) as e:
        build_voyage(read_log(p), vessel)
    msg = str(e.value)
    assert "nowind.mcap" in msg and "missing topic /environment/wind" in msg and "/vessel/pose" in msg


def test_unknown_style_asks_for_a_pipeline(tmp_path, vessel):
    p = tmp_path / "odd.mcap"
    _write_raw(p, [(1, b'{"x": 1, "y": 2, "psi": 0}')], topic="/odd/pose")
    with pytest.raises(LogReadError, match=r"cannot tell the log style.*--pipeline.*/odd/pose"):
        build_voyage(read_log(p), vessel)


def test_wrong_schema_field_is_named(tmp_path, vessel):
    raw = read_log(sample_path("bow1_total"))
    series = [TopicSeries(t, td.schema_name, td.log_time_ns, [json.dumps(r).encode() for r in td.frame.to_dicts()])
              for t, td in raw.topics.items() if t != "/vessel/pose"]
    pose = raw.topics["/vessel/pose"]
    series.append(TopicSeries("/vessel/pose", "dpfdi.VesselPose", pose.log_time_ns,
                              json_payloads('{"north":%.3f,"y":%.3f,"psi":%.5f}', *pose.frame.to_numpy().T)))
    p = tmp_path / "renamed.mcap"
    write_mcap(p, McapContent(series))
    with pytest.raises(LogReadError, match=r"renamed\.mcap: topic /vessel/pose .* has no field 'x'"):
        build_voyage(read_log(p), vessel)


def test_thrust_arrays_of_the_wrong_length_for_the_vessel(vessel):
    five = load_vessel(data_dir("pipelines") / "vessels" / "psv5.toml")
    with pytest.raises(LogReadError, match=r"length 6, but vessel PSV-5 .* has 5 thrusters"):
        build_voyage(read_log(sample_path("bow1_total")), five)


def test_time_going_backwards_is_reported_and_sorted(tmp_path, vessel):
    raw = read_log(sample_path("bow1_total"))
    pose = raw.topics["/vessel/pose"]
    t = pose.log_time_ns.copy()
    t[5000:5100] -= 3_000_000_000  # a clock step back by 3 s for 100 messages
    series = [TopicSeries(k, td.schema_name, td.log_time_ns, [json.dumps(r).encode() for r in td.frame.to_dicts()])
              for k, td in raw.topics.items() if k != "/vessel/pose"]
    p = tmp_path / "back.mcap"
    write_mcap(p, McapContent(series))
    # re-write with the pose messages in their original file order, times stepped back
    body = [(int(ti), json.dumps(r).encode()) for ti, r in zip(t, pose.frame.to_dicts(), strict=True)]
    p2 = tmp_path / "pose_back.mcap"
    _write_raw(p2, body)
    merged = read_log(p)
    back = read_log(p2)
    topics = dict(merged.topics) | {"/vessel/pose": back.topics["/vessel/pose"]}
    voy = build_voyage(type(merged)(p2, topics, {}, {}), vessel)
    assert any("/vessel/pose: time goes backwards" in w for w in voy.warnings)
    assert voy.valid.mean() > 0.95


def test_nan_and_null_values_are_dropped_and_counted(tmp_path, vessel):
    raw = read_log(sample_path("bow1_total"))
    series = []
    for k, td in raw.topics.items():
        rows = td.frame.to_dicts()
        if k == "/environment/wind":
            for r in rows[100:120]:
                r["speed"] = None
        series.append(TopicSeries(k, td.schema_name, td.log_time_ns, [json.dumps(r).encode() for r in rows]))
    p = tmp_path / "nulls.mcap"
    write_mcap(p, McapContent(series))
    voy = build_voyage(read_log(p), vessel)
    assert any("/environment/wind: 20 messages with NaN" in w for w in voy.warnings)


def test_a_log_that_is_all_gap(tmp_path, vessel):
    raw = read_log(sample_path("bow1_total"))
    series = []
    for k, td in raw.topics.items():
        t = td.log_time_ns - raw.start_ns
        keep = t < 60e9 if k == "/environment/wind" else t > 600e9
        rows = [r for r, m in zip(td.frame.to_dicts(), keep, strict=True) if m]
        series.append(TopicSeries(k, td.schema_name, td.log_time_ns[keep], [json.dumps(r).encode() for r in rows]))
    p = tmp_path / "gaps.mcap"
    write_mcap(p, McapContent(series))
    with pytest.raises(LogReadError, match=r"gaps\.mcap: no stretch of the log has every needed signal"):
        build_voyage(read_log(p), vessel)


def test_every_logger_mapping_loads():
    root = data_dir("pipelines")
    files = [f for f in root.iterdir() if f.name.endswith(".toml") and f.name[:-5] not in PROCESSING]
    files += [f for f in (root / "loggers").iterdir() if f.name.endswith(".toml")]
    assert len(files) >= 3
    for f in files:
        p = load_pipeline(f)
        assert p.rate_hz > 0 and p.max_gap_s > 0


@pytest.mark.parametrize("edit, words", [
    ({"pipeline": {"name": "x", "rate_hz": -1, "max_gap_s": 5}}, "pipeline.rate_hz must be a positive number"),
    ({"heading": {"topic": "/h", "field": "h", "unit": "grad"}}, "heading.unit must be one of"),
    ({"wind": {"topic": "/w"}}, "missing key wind.speed"),
    ({"extra": {}}, "unknown section [extra]"),
    ({"thrust": {"index": "ThrusterNR"}}, "unknown key thrust.index"),
])
def test_pipeline_errors_name_file_and_key(edit, words):
    import tomllib

    doc = tomllib.loads((data_dir("pipelines") / "osc.toml").read_text())
    for section, table in edit.items():
        doc[section] = {**doc.get(section, {}), **table} if section == "thrust" else table
    with pytest.raises(PipelineFileError) as e:
        parse_pipeline(doc, "mine.toml")
    assert "mine.toml" in str(e.value) and words in str(e.value)
