"""Sensors of the simulated vessel: sample the truth at each topic's own rate, with noise, jitter and the
odd duplicate, and format the messages of either log style of the contract."""

from __future__ import annotations

import json

import numpy as np

from ..logio.writer import TopicSeries, json_payloads
from ..model.vessel import Vessel
from ..resources import schema_text
from ..units import mps_to_knots, ned_to_geodetic, rad_to_deg_360
from .environment import gauss_markov, wave_motion
from .physics import wrap_angle
from .run import SimResult
from .scenario import Scenario


def sample_times(rng, duration_s: float, rate_hz: float, jitter_fraction: float, dup_p: float) -> np.ndarray:
    """Sample times (s) at `rate_hz` with uniform jitter of a fraction of the period; some repeated."""
    nominal = np.arange(0.0, duration_s, 1.0 / rate_hz)
    t = nominal + rng.uniform(0.0, jitter_fraction / rate_hz, len(nominal))
    t = t[t <= duration_s]
    dup = rng.random(len(t)) < dup_p
    return np.sort(np.concatenate([t, t[dup]]))


def _interp(t, sim: SimResult, values: np.ndarray) -> np.ndarray:
    if values.ndim == 1:
        return np.interp(t, sim.t, values)
    return np.stack([np.interp(t, sim.t, values[:, j]) for j in range(values.shape[1])], axis=1)


def _ns(scenario: Scenario, t: np.ndarray) -> np.ndarray:
    return scenario.start_ns + np.round(t * 1e9).astype(np.int64)


class _Truth:
    """Measured signals on demand, noise drawn in a fixed order so a run is reproducible byte for byte."""

    def __init__(self, scenario: Scenario, sim: SimResult):
        self.sc, self.sim = scenario, sim
        self.rng = np.random.default_rng(scenario.seed + 7919)
        dt = sim.t[1] - sim.t[0]
        self.wave = wave_motion(self.rng, sim.t, scenario.wave_amplitude_m, scenario.wave_period_s,
                                np.deg2rad(scenario.wave_yaw_amplitude_deg))
        self.gnss_bias = gauss_markov(self.rng, len(sim.t), dt, scenario.gnss_bias_time_constant_s,
                                      scenario.gnss_bias_std_m, 2)

    def times(self, rate_hz: float) -> np.ndarray:
        sc = self.sc
        return sample_times(self.rng, sc.duration_s, rate_hz, sc.jitter_fraction, sc.duplicate_probability)

    def pose(self, t):
        sc, sim = self.sc, self.sim
        psi_unwrapped = np.unwrap(sim.eta[:, 2])
        base = np.column_stack([sim.eta[:, :2] + self.gnss_bias, psi_unwrapped]) + self.wave
        p = _interp(t, sim, base)
        p[:, :2] += self.rng.normal(0.0, sc.position_noise_m, (len(t), 2))
        p[:, 2] = wrap_angle(p[:, 2] + self.rng.normal(0.0, np.deg2rad(sc.heading_noise_deg), len(t)))
        return p

    def velocity(self, t):
        v = _interp(t, self.sim, self.sim.nu)
        return v + self.rng.normal(0.0, [0.01, 0.01, 1e-4], (len(t), 3))

    def wind(self, t):
        sc, sim = self.sc, self.sim
        speed = np.maximum(np.interp(t, sim.t, sim.wind_speed) + self.rng.normal(0, sc.wind_speed_noise_mps, len(t)), 0)
        direction = wrap_angle(np.interp(t, sim.t, sim.wind_from)
                               + self.rng.normal(0, np.deg2rad(sc.wind_direction_noise_deg), len(t)))
        return speed, direction


def osc_series(scenario: Scenario, vessel: Vessel, sim: SimResult) -> list[TopicSeries]:
    """Topics of contract section 1a, including /sim/truth."""
    m = _Truth(scenario, sim)
    out = []
    t = m.times(scenario.pose_rate_hz)
    p = m.pose(t)
    out.append(TopicSeries("/vessel/pose", "dpfdi.VesselPose", _ns(scenario, t),
                           json_payloads('{"x":%.4f,"y":%.4f,"psi":%.6f}', p[:, 0], p[:, 1], p[:, 2])))
    if scenario.log_velocity:
        t = m.times(scenario.pose_rate_hz)
        v = m.velocity(t)
        out.append(TopicSeries("/vessel/velocity", "dpfdi.VesselVelocity", _ns(scenario, t),
                               json_payloads('{"u":%.5f,"v":%.5f,"r":%.7f}', v[:, 0], v[:, 1], v[:, 2])))
    for topic, values in (("/thrusters/command", sim.command_n), ("/thrusters/feedback", sim.delivered_n)):
        t = m.times(scenario.command_rate_hz)
        idx = np.minimum(np.searchsorted(sim.t, t, side="right") - 1, len(sim.t) - 1)
        rows = values[idx]
        if sim.angle_rad is None:
            payloads = [json.dumps({"thrust": [round(x, 1) for x in r]}).encode() for r in rows.tolist()]
            out.append(TopicSeries(topic, "dpfdi.ThrusterCommand", _ns(scenario, t), payloads))
            continue
        # turning azimuths: the contract's optional angle (rad) of each azimuth thruster, null for the fixed ones
        azi = [th.kind == "azimuth" for th in vessel.thrusters]
        payloads = [json.dumps({"thrust": [round(x, 1) for x in r],
                                "angle": [round(a, 5) if z else None for a, z in zip(g, azi, strict=True)]}).encode()
                    for r, g in zip(rows.tolist(), sim.angle_rad[idx].tolist(), strict=True)]
        out.append(TopicSeries(topic, "dpfdi.ThrusterCommand", _ns(scenario, t), payloads,
                               _with_property("dpfdi.ThrusterCommand", "angle", ANGLE_PROPERTY)))
    t = m.times(scenario.wind_rate_hz)
    speed, direction = m.wind(t)
    out.append(TopicSeries("/environment/wind", "dpfdi.Wind", _ns(scenario, t),
                           json_payloads('{"speed":%.3f,"direction_from":%.5f}', speed, direction)))
    t = np.arange(0.0, scenario.duration_s, 1.0)
    idx = np.minimum(np.searchsorted(sim.t, t, side="right") - 1, len(sim.t) - 1)
    sp = sim.setpoint[idx]
    out.append(TopicSeries("/dp/setpoint", "dpfdi.VesselPose", _ns(scenario, t),
                           json_payloads('{"x":%.3f,"y":%.3f,"psi":%.6f}', sp[:, 0], sp[:, 1], sp[:, 2])))
    eff = sim.effectiveness[idx]
    out.append(TopicSeries("/sim/truth", "dpfdi.SimTruth", _ns(scenario, t),
                           [json.dumps({"effectiveness": r}).encode() for r in eff.tolist()]))
    return out


# The contract's optional azimuth angles (version 1.1). The shipped schemas leave them out, so that the logs without
# angles (every sample log) stay byte for byte what they were; a log that carries angles carries them in its schema.
ANGLE_PROPERTY = {"type": "array", "items": {"type": ["number", "null"]},
                  "description": "commanded direction of thrust per thruster in vessel-file order, rad (null: fixed)"}
ANGLE_DEG_PROPERTY = {"type": "number", "description": "commanded direction of thrust of an azimuth thruster, deg"}


def _with_property(schema_name: str, name: str, prop: dict) -> bytes:
    """The shipped schema with one more optional property."""
    doc = json.loads(schema_text(schema_name))
    doc["properties"][name] = prop
    return json.dumps(doc, indent=2).encode()


def vessel_series(scenario: Scenario, vessel: Vessel, sim: SimResult) -> list[TopicSeries]:
    """Topics of contract section 1b, as a ship's DP logger records them."""
    m = _Truth(scenario, sim)
    out = []
    t = m.times(scenario.gnss_rate_hz)
    p = m.pose(t)
    lat, lon = ned_to_geodetic(p[:, 0], p[:, 1], scenario.origin_lat_deg, scenario.origin_lon_deg)
    out.append(TopicSeries("/gnss/fix", "dpfdi.GnssFix", _ns(scenario, t),
                           json_payloads('{"latitude_deg":%.9f,"longitude_deg":%.9f}', lat, lon)))
    t = m.times(scenario.heading_rate_hz)
    hdg = rad_to_deg_360(m.pose(t)[:, 2])
    out.append(TopicSeries("/gyro/heading", "dpfdi.Heading", _ns(scenario, t),
                           json_payloads('{"heading_deg":%.4f}', np.where(hdg >= 359.99995, 0.0, hdg))))
    for j, th in enumerate(vessel.thrusters):
        t = m.times(scenario.thruster_setpoint_rate_hz)
        idx = np.minimum(np.searchsorted(sim.t, t, side="right") - 1, len(sim.t) - 1)
        pct = sim.command_n[idx, j] / th.max_thrust_n * 100.0
        if sim.angle_rad is not None and th.kind == "azimuth":  # the contract's optional angle_deg
            out.append(TopicSeries(f"/thrusters/{th.name}/command", "dpfdi.ThrusterSetpoint", _ns(scenario, t),
                                   json_payloads('{"percent":%.3f,"angle_deg":%.3f}', pct,
                                                 np.rad2deg(sim.angle_rad[idx, j])),
                                   _with_property("dpfdi.ThrusterSetpoint", "angle_deg", ANGLE_DEG_PROPERTY)))
        else:
            out.append(TopicSeries(f"/thrusters/{th.name}/command", "dpfdi.ThrusterSetpoint", _ns(scenario, t),
                                   json_payloads('{"percent":%.3f}', pct)))
    t = m.times(scenario.wind_rate_hz)
    speed, direction = m.wind(t)
    psi = np.interp(t, sim.t, np.unwrap(sim.eta[:, 2]))
    nu = _interp(t, sim, sim.nu)
    wn, we = speed * np.cos(direction + np.pi), speed * np.sin(direction + np.pi)
    c, s = np.cos(psi), np.sin(psi)
    rel_u = c * wn + s * we - nu[:, 0]
    rel_v = -s * wn + c * we - nu[:, 1]
    rel_speed = np.hypot(rel_u, rel_v)
    angle = rad_to_deg_360(np.arctan2(-rel_v, -rel_u))
    out.append(TopicSeries("/anemometer", "dpfdi.RelativeWind", _ns(scenario, t),
                           json_payloads('{"speed_kn":%.3f,"angle_deg":%.3f}', mps_to_knots(rel_speed),
                                         np.where(angle >= 359.9995, 0.0, angle))))
    return out
