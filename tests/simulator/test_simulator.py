import hashlib

import numpy as np
import pytest
from mcap.reader import make_reader

from dpfdi_batch.errors import PipelineFileError
from dpfdi_batch.resources import scenario_path
from dpfdi_batch.simulator import load_scenario, parse_scenario, resolve_vessel, simulate_run
from dpfdi_batch.simulator.control import allocation_matrix, redistributed_allocation
from dpfdi_batch.simulator.samples import SAMPLES

from ..conftest import make_log, sample_path

OSC_TOPICS = {"/vessel/pose": "dpfdi.VesselPose", "/vessel/velocity": "dpfdi.VesselVelocity",
              "/thrusters/command": "dpfdi.ThrusterCommand", "/environment/wind": "dpfdi.Wind",
              "/dp/setpoint": "dpfdi.VesselPose", "/thrusters/feedback": "dpfdi.ThrusterCommand",
              "/sim/truth": "dpfdi.SimTruth"}


def _run(vessel, **extra):
    doc = {"scenario": {"name": "t", "duration_s": 1500.0, "seed": 11}, "wind": {"speed_mps": 10.0, "from_deg": 70.0}}
    doc.update(extra)
    return simulate_run(parse_scenario(doc, "t"), vessel)


def test_fault_free_run_holds_position_in_10_mps_wind(vessel):
    sim = _run(vessel)
    settled = sim.t > 300
    excursion = np.hypot(sim.eta[settled, 0], sim.eta[settled, 1])
    assert excursion.max() < 3.0
    assert np.rad2deg(np.abs(sim.eta[settled, 2])).max() < 3.0


@pytest.mark.parametrize("thruster", ["bow1", "bow2", "stern1", "stern2", "main_port", "main_stbd"])
def test_each_failure_measurably_degrades_the_station_keeping(vessel, thruster):
    wind = {"speed_mps": 15.0, "from_deg": 20.0 if thruster.startswith("main") else 70.0}
    healthy = _run(vessel, wind=wind)
    failed = _run(vessel, wind=wind, failures=[{"thruster": thruster, "onset_s": 900.0}])
    after = healthy.t > 900

    def error(sim):
        return np.hypot(sim.eta[after, 0], sim.eta[after, 1]) + 41.35 * np.abs(sim.eta[after, 2])

    assert error(failed).max() > 1.5 * error(healthy).max()
    j = vessel.names.index(thruster)
    assert np.all(failed.delivered_n[after, j] == 0.0)
    assert np.abs(failed.command_n[after, j]).mean() > 1e3  # the command keeps going, as in the paper


def test_partial_failure_delivers_its_fraction(vessel):
    sim = _run(vessel, failures=[{"thruster": "stern1", "onset_s": 600.0, "effectiveness": 0.4, "end_s": 900.0}])
    j = vessel.names.index("stern1")
    on = (sim.t > 700) & (sim.t < 899)
    assert np.allclose(sim.effectiveness[on, j], 0.4)
    assert np.all(sim.effectiveness[sim.t > 901, j] == 1.0)


def test_allocation_reproduces_the_demand_when_nothing_saturates(vessel):
    A = allocation_matrix(vessel)
    rng = np.random.default_rng(0)
    for tau in rng.normal(0, [2e4, 3e4, 1e6], (20, 3)):
        u = A @ tau
        assert np.all(np.abs(u) < vessel.max_thrust_n)
        np.testing.assert_allclose(vessel.T @ u, tau, rtol=1e-9, atol=1e-6)
        # thrusters of one group share one demand
        assert u[0] == pytest.approx(u[1]) and u[2] == pytest.approx(u[3]) and u[4] == pytest.approx(u[5])


def test_a_redistributing_allocation_gives_a_saturated_or_tripped_thrusters_share_to_the_others(vessel):
    """A yaw moment the bow pair alone cannot give with bow1 tripped: bow2 saturates, the rest comes from the stern
    tunnels and the mains' differential thrust, and the whole demand is met within every rating."""
    upper, lower = vessel.max_thrust_n, -vessel.max_thrust_n
    available = np.array([name != "bow1" for name in vessel.names])
    tau = np.array([0.0, 1.0e5, 6.0e6])
    u = redistributed_allocation(vessel.T, tau, upper, lower, available, vessel.max_thrust_n)
    assert u[0] == 0.0 and u[1] == pytest.approx(upper[1])  # bow1 deselected, bow2 at its rating
    assert np.all(u <= upper + 1e-6) and np.all(u >= lower - 1e-6)
    np.testing.assert_allclose(vessel.T @ u, tau, rtol=1e-9, atol=1e-3)
    assert u[4] != pytest.approx(u[5])  # the mains push unequally: a moment of their own
    clipped = np.clip(allocation_matrix(vessel) @ tau, lower, upper)  # the grouped default, bow1 delivering nothing
    assert np.abs(vessel.T @ (clipped * available) - tau).max() > 1e4


def test_a_redistributing_allocation_keeps_azimuths_fixed():
    doc = {"scenario": {"name": "t", "duration_s": 10.0, "seed": 1}, "dp": {"allocation": "redistributed",
                                                                           "azimuths": "turning"}}
    with pytest.raises(PipelineFileError, match=r"cannot be combined with dp\.azimuths = 'turning'"):
        parse_scenario(doc, "t")


def test_same_seed_gives_the_same_bytes(tmp_path):
    same = {"name": "repro", "duration_s": 200.0}
    a = make_log(tmp_path / "a.mcap", scenario=same)
    b = make_log(tmp_path / "b.mcap", scenario=same)
    c = make_log(tmp_path / "c.mcap", scenario={**same, "seed": 4})
    digest = [hashlib.sha256(p.read_bytes()).hexdigest() for p in (a, b, c)]
    assert digest[0] == digest[1] != digest[2]


@pytest.mark.parametrize("sample", SAMPLES, ids=lambda s: s.stem)
def test_every_sample_log_opens_with_the_mcap_library(sample):
    with open(sample_path(sample.stem), "rb") as fh:
        reader = make_reader(fh, validate_crcs=True)
        summary = reader.get_summary()
        topics = {ch.topic: summary.schemas[ch.schema_id].name for ch in summary.channels.values()}
        counts = summary.statistics.channel_message_counts
        assert sum(1 for _ in reader.iter_messages()) == sum(counts.values())
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    if sample.style == "osc":
        assert topics == OSC_TOPICS
        assert meta["dpfdi.scenario"]["name"] == sample.scenario
    else:
        expected = {"/gnss/fix": "dpfdi.GnssFix", "/gyro/heading": "dpfdi.Heading", "/anemometer": "dpfdi.RelativeWind"}
        expected |= {f"/thrusters/{n}/command": "dpfdi.ThrusterSetpoint"
                     for n in ("bow1", "bow2", "stern1", "stern2", "main_port", "main_stbd")}
        assert topics == expected
    assert sample_path(sample.stem).stat().st_size < 5e6


def test_every_shipped_scenario_parses():
    for s in SAMPLES:
        sc, _ = load_scenario(scenario_path(s.scenario))
        vessel, _ = resolve_vessel(sc.vessel)
        assert {f.thruster for f in sc.failures} <= set(vessel.names)


def test_sample_logs_regenerate_byte_for_byte(tmp_path):
    from dpfdi_batch.simulator import write_simulated_log

    for stem in ("fault_free", "vessel_style_main_port"):
        s = next(x for x in SAMPLES if x.stem == stem)
        sc, text = load_scenario(scenario_path(s.scenario))
        vessel, vessel_text = resolve_vessel(sc.vessel)
        out = tmp_path / f"{stem}.mcap"
        write_simulated_log(sc, text, vessel, vessel_text, out, s.style)
        assert out.read_bytes() == sample_path(stem).read_bytes()


def test_turning_azimuths_are_simulated_logged_and_read(tmp_path):
    """[dp] azimuths = "turning": the allocation turns PSV-5's forward azimuth, the log carries its angle (rad, null
    for the fixed thrusters, declared in the schema) and in the vessel style its angle_deg, and the analysis reads
    it sample by sample."""
    import json as _json

    from mcap.reader import make_reader

    from dpfdi_batch.runner import load_voyage
    from dpfdi_batch.simulator import parse_scenario, resolve_vessel, simulate_run, write_simulated_log

    doc = {"scenario": {"name": "azi", "duration_s": 600.0, "seed": 11, "vessel": "psv5", "warmup_s": 300.0},
           "wind": {"speed_mps": 12.0, "from_deg": 270.0}, "dp": {"azimuths": "turning"}}
    sc = parse_scenario(doc, "azi")
    vessel, text = resolve_vessel("psv5")
    j = vessel.names.index("azi_fwd")
    file_angle = vessel.thrusters[j].angle_rad
    sim = simulate_run(sc, vessel)
    assert np.max(np.abs(sim.angle_rad[:, j] - file_angle)) > np.deg2rad(20.0)  # it turned
    fixed = [i for i, t in enumerate(vessel.thrusters) if t.kind != "azimuth"]
    assert np.all(sim.angle_rad[:, fixed] == [vessel.thrusters[i].angle_rad for i in fixed])
    path = tmp_path / "azi.mcap"
    write_simulated_log(sc, _json.dumps(doc), vessel, text, path)
    with open(path, "rb") as fh:
        reader = make_reader(fh)
        msgs = [(s, _json.loads(m.data)) for s, _c, m in reader.iter_messages(topics=["/thrusters/command"])]
    schema, first = msgs[0]
    assert "angle" in _json.loads(schema.data)["properties"]
    assert first["angle"][j] is not None and all(first["angle"][i] is None for i in fixed)
    voyage, _ = load_voyage(path)
    logged = voyage.thrust_angles[:, j]
    assert np.isfinite(logged).mean() > 0.99 and abs(np.nanmean(logged) - file_angle) > np.deg2rad(20.0)
    assert voyage.thrust_columns is not None
    np.testing.assert_allclose(voyage.thrust_columns[:, 0, j], np.cos(np.nan_to_num(logged, nan=file_angle)))
    vstyle = tmp_path / "azi_vessel.mcap"
    write_simulated_log(sc, _json.dumps(doc), vessel, text, vstyle, style="vessel")
    with open(vstyle, "rb") as fh:
        cmd = make_reader(fh).iter_messages(topics=["/thrusters/azi_fwd/command"])
        assert "angle_deg" in _json.loads(next(cmd)[2].data)


def test_true_wind_curves_may_depart_from_blendermanns_form(vessel):
    """A scenario's wind_coefficients.departure adds a cos 2g, b sin 2g, c sin g to the curves the simulated vessel
    feels, so that a fit of Blendermann's form is not handed the truth's shape; the wrong length is an error."""
    doc = {"scenario": {"name": "t", "duration_s": 60.0, "seed": 1},
           "wind_coefficients": {"departure": [0.1, -0.15, 0.03]}}
    curve = parse_scenario(doc, "t").wind_curve(300.0, 900.0)
    plain = parse_scenario({"scenario": doc["scenario"]}, "t").wind_curve(300.0, 900.0)
    g = np.deg2rad(np.array([0.0, 45.0, 90.0]))
    np.testing.assert_allclose(curve(g) - plain(g), [[0.1, 0.0, 0.0], [0.0, -0.15, 0.03 * np.sin(g[1])],
                                                     [-0.1, 0.0, 0.03]], atol=1e-12)
    with pytest.raises(PipelineFileError, match="departure"):
        parse_scenario({**doc, "wind_coefficients": {"departure": [0.1, 0.2]}}, "t")
