"""Sensors and the MCAP file of an outside run: contract section 1a (`osc` style), written with the mcap library
and the project's JSON schemas, nothing else of the project."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np
from mcap.writer import CompressionType, Writer

from .hulls import Hull
from .sim import Run

SCHEMAS = Path(__file__).resolve().parents[2] / "schemas"
START_NS = 1_767_000_000_000_000_000
ANGLE = {"type": "array", "items": {"type": ["number", "null"]},
         "description": "commanded direction of thrust per thruster in vessel-file order, rad (null: fixed)"}


def _schema(name: str, extra: dict | None = None) -> bytes:
    doc = json.loads((SCHEMAS / f"{name}.json").read_text())
    if extra:
        doc["properties"].update(extra)
    return json.dumps(doc).encode()


def _times(rng, duration_s: float, rate_hz: float) -> np.ndarray:
    t = np.arange(0.0, duration_s, 1.0 / rate_hz) + rng.uniform(0.0, 0.1 / rate_hz, int(np.ceil(duration_s * rate_hz)))
    return t[t <= duration_s]


def _wrap(a):
    return np.pi - np.mod(np.pi - a, 2 * np.pi)


def _gauss_markov(rng, n: int, dt: float, tau: float, std: float, dims: int) -> np.ndarray:
    a = np.exp(-dt / tau)
    w = rng.normal(0.0, std * np.sqrt(1 - a * a), (n, dims))
    out = np.zeros((n, dims))
    out[0] = rng.normal(0.0, std, dims)
    for k in range(1, n):  # noise generation before the log is written, not analysis: n is a few thousand
        out[k] = a * out[k - 1] + w[k]
    return out


def topics(hull: Hull, run: Run, seed: int, log_velocity: bool) -> list[tuple[str, str, bytes, np.ndarray, list]]:
    """(topic, schema name, schema, times s, payloads) of every channel."""
    rng = np.random.default_rng(seed + 104729)
    dur = float(run.t[-1])
    out = []
    t = _times(rng, dur, 5.0)
    bias = _gauss_markov(rng, int(dur) + 2, 1.0, 900.0, 0.3, 2)
    x = np.interp(t, run.t, run.eta[:, 0]) + np.interp(t, np.arange(len(bias)), bias[:, 0]) + rng.normal(0, 0.2, len(t))
    y = np.interp(t, run.t, run.eta[:, 1]) + np.interp(t, np.arange(len(bias)), bias[:, 1]) + rng.normal(0, 0.2, len(t))
    psi = _wrap(np.interp(t, run.t, np.unwrap(run.eta[:, 2])) + rng.normal(0, np.deg2rad(0.05), len(t)))
    out.append(("/vessel/pose", "dpfdi.VesselPose", _schema("dpfdi.VesselPose"), t,
                [{"x": round(a, 4), "y": round(b, 4), "psi": round(c, 6)} for a, b, c in zip(x, y, psi, strict=True)]))
    if log_velocity:
        t = _times(rng, dur, 5.0)
        v = np.stack([np.interp(t, run.t, run.nu[:, j]) for j in range(3)], axis=1)
        v += rng.normal(0.0, [0.01, 0.01, 1e-4], v.shape)
        out.append(("/vessel/velocity", "dpfdi.VesselVelocity", _schema("dpfdi.VesselVelocity"), t,
                    [{"u": round(a, 5), "v": round(b, 5), "r": round(c, 7)} for a, b, c in v.tolist()]))
    t = _times(rng, dur, 2.0)
    idx = np.minimum(np.searchsorted(run.t, t, side="right") - 1, len(run.t) - 1)
    azi = [th.kind == "azimuth" for th in hull.thrusters]
    out.append(("/thrusters/command", "dpfdi.ThrusterCommand", _schema("dpfdi.ThrusterCommand", {"angle": ANGLE}), t,
                [{"thrust": [round(f, 1) for f in c],
                  "angle": [round(a, 5) if z else None for a, z in zip(g, azi, strict=True)]}
                 for c, g in zip(run.command_n[idx].tolist(), run.angle_rad[idx].tolist(), strict=True)]))
    t = _times(rng, dur, 1.0)
    speed = np.maximum(np.interp(t, run.t, run.wind_speed) + rng.normal(0, 0.3, len(t)), 0.0)
    direction = _wrap(np.interp(t, run.t, np.unwrap(run.wind_from)) + rng.normal(0, np.deg2rad(2.0), len(t)))
    out.append(("/environment/wind", "dpfdi.Wind", _schema("dpfdi.Wind"), t,
                [{"speed": round(a, 3), "direction_from": round(b, 5)} for a, b in zip(speed, direction, strict=True)]))
    t = np.arange(0.0, dur, 1.0)
    sp = run.setpoint
    out.append(("/dp/setpoint", "dpfdi.VesselPose", _schema("dpfdi.VesselPose"), t,
                [{"x": float(sp[0]), "y": float(sp[1]), "psi": round(float(sp[2]), 6)}] * len(t)))
    idx = np.minimum(np.searchsorted(run.t, t, side="right") - 1, len(run.t) - 1)
    out.append(("/sim/truth", "dpfdi.SimTruth", _schema("dpfdi.SimTruth"), t,
                [{"effectiveness": [round(e, 4) for e in r]} for r in run.effectiveness[idx].tolist()]))
    return out


def write_log(path: Path, hull: Hull, run: Run, doc: dict) -> None:
    """The run as an MCAP file at `path` (written beside it, then renamed), its scenario in `dpfdi.scenario`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    with os.fdopen(fd, "wb") as f:
        w = Writer(f, compression=CompressionType.ZSTD)
        w.start(profile="", library="dpfdi-benchmarks-outside")
        messages = []
        for topic, name, schema, t, payloads in topics(hull, run, doc["seed"], doc.get("log_velocity", True)):
            sid = w.register_schema(name=name, encoding="jsonschema", data=schema)
            cid = w.register_channel(topic=topic, message_encoding="json", schema_id=sid)
            ns = START_NS + np.round(t * 1e9).astype(np.int64)
            messages += [(int(n), cid, json.dumps(p, separators=(",", ":")).encode())
                         for n, p in zip(ns, payloads, strict=True)]
        messages.sort(key=lambda m: m[0])
        for seq, (ns, cid, data) in enumerate(messages):
            w.add_message(channel_id=cid, log_time=ns, publish_time=ns, data=data, sequence=seq)
        w.add_metadata("dpfdi.scenario", {
            "name": doc["name"], "style": "osc", "seed": str(doc["seed"]), "duration_s": repr(doc["duration_s"]),
            "vessel": hull.key, "failures": json.dumps(doc["failures"]),
            "wind": json.dumps({"speed_mps": doc["wind_mps"], "from_deg": doc["wind_from_deg"]}),
            "current": json.dumps({"speed_mps": doc["current_mps"], "to_deg": doc["current_to_deg"]}),
            "simulator": "MCSimPython hull via benchmarks/outside", "scenario_json": json.dumps(doc, sort_keys=True)})
        w.add_attachment(create_time=START_NS, log_time=START_NS, name="vessel.toml", media_type="application/toml",
                         data=hull.vessel_toml().encode())
        w.finish()
    os.replace(tmp, path)
