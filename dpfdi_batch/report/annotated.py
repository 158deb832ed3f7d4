"""The annotated MCAP: every original schema, channel, message, attachment and metadata record of the input,
plus the analysis under /dpfdi/ (residual and threshold, window verdicts, predicted pose, mode residuals,
episodes as foxglove.Log) and the report and summary as attachments."""

from __future__ import annotations

import heapq
import json
from collections.abc import Iterator
from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from ..analysis import Analysis
from ..errors import LogReadError
from ..evidence import Evidence
from ..logio.writer import atomic_output, commit_atomic
from ..resources import schema_text

LOG_LEVEL = {"INFO": 2, "WARNING": 3, "ERROR": 4}


def _finite(x) -> float:
    return round(float(x), 6) if np.isfinite(x) else 0.0


def analysis_messages(analysis: Analysis, ev: Evidence) -> list[tuple[int, str, bytes]]:
    """(log_time_ns, topic, JSON payload) of every new message, sorted by time."""
    voy = analysis.voyage
    ns = voy.start_ns + np.round(voy.t_s * 1e9).astype(np.int64)
    out: list[tuple[int, str, bytes]] = []
    ok = np.flatnonzero(np.isfinite(ev.residual))
    for i in ok.tolist():
        r, lim = ev.residual[i], ev.limit[i]
        out.append((int(ns[i]), "/dpfdi/residual", (
            f'{{"r_m":{r:.4f},"limit_m":{lim:.4f},"ratio":{r / lim:.4f},"window_start_s":{ev.window_start_s[i]:.1f}}}'
        ).encode()))
        p = ev.predicted[i]
        out.append((int(ns[i]), "/dpfdi/prediction", f'{{"x":{p[0]:.4f},"y":{p[1]:.4f},"psi":{p[2]:.6f}}}'.encode()))
    v = analysis.verdicts
    for k, s in enumerate(v.starts.tolist()):
        b = v.bias[k]
        out.append((int(ns[s]), "/dpfdi/window", json.dumps({
            "start_s": round(float(voy.t_s[s]), 3), "ratio_max": _finite(v.ratio_max[k]),
            "alarm": bool(v.ratio_max[k] > 1.0), "bias_x_n": _finite(b[0]), "bias_y_n": _finite(b[1]),
            "bias_n_nm": _finite(b[2])}).encode()))
    names = voy.vessel.names
    for k, e in enumerate(analysis.episodes, 1):
        iso = e.isolation
        t0 = voy.start_ns + int(round(e.detected_at_s * 1e9))
        for j, off in enumerate(iso.t_offsets_s.tolist()):
            res = {n: round(float(iso.mode_residuals[i, j]), 4) for i, n in enumerate(names)}
            out.append((t0 + int(round(off * 1e9)), "/dpfdi/mode_residual",
                        json.dumps({"episode": k, "offset_s": off, "residual_m": res}).encode()))
        who = e.thruster or f"{e.group} group (thruster undecided)"
        eff = "" if e.effectiveness is None else f", delivering about {e.effectiveness:.0%}"
        text = (f"episode {k}: {who} failed (p = {max(e.probabilities.values()):.2f}, group {e.group} "
                f"p = {e.group_probability:.2f}{eff})")
        out.append((t0, "/dpfdi/episodes", _log(t0, "ERROR", text)))
        if e.ended_at_s is not None:
            t1 = voy.start_ns + int(round(e.ended_at_s * 1e9))
            out.append((t1, "/dpfdi/episodes", _log(t1, "INFO", f"episode {k} ended: the healthy model fits again")))
    out.sort(key=lambda m: m[0])
    return out


def _log(t_ns: int, level: str, message: str) -> bytes:
    return json.dumps({"timestamp": {"sec": t_ns // 1_000_000_000, "nsec": t_ns % 1_000_000_000},
                       "level": LOG_LEVEL[level], "message": message, "name": "dpfdi-batch", "file": "", "line": 0
                       }).encode()


NEW_TOPICS = {"/dpfdi/residual": "dpfdi.Residual", "/dpfdi/prediction": "dpfdi.VesselPose",
              "/dpfdi/window": "dpfdi.WindowVerdict", "/dpfdi/mode_residual": "dpfdi.ModeResidual",
              "/dpfdi/episodes": "foxglove.Log"}


def write_annotated(source: Path, out: Path, analysis: Analysis, ev: Evidence, metadata: dict[str, dict[str, str]],
                    attachments: dict[str, tuple[str, bytes]]) -> None:
    """Copy `source` into `out` (atomically) with the analysis added. Raises LogReadError if the source cannot
    be read as a whole (a damaged log is analysed from what was readable, but not copied)."""
    tmp = atomic_output(out)
    try:
        with open(source, "rb") as fin, open(tmp, "wb") as fout:
            reader = make_reader(fin, validate_crcs=True)
            try:
                summary = reader.get_summary()
                header = reader.get_header()
            except Exception as err:
                raise LogReadError(f"{source}: cannot copy a damaged log into an annotated MCAP ({err})") from err
            if summary is None:
                raise LogReadError(f"{source}: has no summary section; cannot copy it into an annotated MCAP")
            w = Writer(fout, compression=CompressionType.ZSTD, chunk_size=1 << 20)
            w.start(profile=header.profile, library="dpfdi-batch (annotated copy)")
            schema_map = {sid: w.register_schema(s.name, s.encoding, s.data) for sid, s in summary.schemas.items()}
            channel_map = {cid: w.register_channel(c.topic, c.message_encoding, schema_map.get(c.schema_id, 0),
                                                   dict(c.metadata)) for cid, c in summary.channels.items()}
            new_schema = {}
            for name in dict.fromkeys(NEW_TOPICS.values()):
                new_schema[name] = w.register_schema(name, "jsonschema", schema_text(name).encode())
            new_channel = {t: w.register_channel(t, "json", new_schema[s]) for t, s in NEW_TOPICS.items()}
            seq = dict.fromkeys(NEW_TOPICS, 0)

            def original() -> Iterator[tuple[int, int, object]]:
                for _schema, _channel, message in reader.iter_messages(log_time_order=True):
                    yield message.log_time, 0, message

            def added() -> Iterator[tuple[int, int, object]]:
                for t, topic, data in analysis_messages(analysis, ev):
                    yield t, 1, (topic, data)

            try:
                for t, kind, item in heapq.merge(original(), added(), key=lambda m: (m[0], m[1])):
                    if kind == 0:
                        w.add_message(channel_map[item.channel_id], log_time=item.log_time, data=item.data,
                                      publish_time=item.publish_time, sequence=item.sequence)
                    else:
                        topic, data = item
                        w.add_message(new_channel[topic], log_time=t, data=data, publish_time=t,
                                      sequence=seq[topic])
                        seq[topic] += 1
                for att in reader.iter_attachments():
                    w.add_attachment(att.create_time, att.log_time, att.name, att.media_type, att.data)
                for meta in reader.iter_metadata():
                    w.add_metadata(meta.name, dict(meta.metadata))
            except LogReadError:
                raise
            except Exception as err:
                raise LogReadError(f"{source}: cannot copy a damaged log into an annotated MCAP ({err})") from err
            t_att = analysis.voyage.start_ns
            for name, (media, data) in attachments.items():
                w.add_attachment(t_att, t_att, name, media, data)
            for name, data in metadata.items():
                w.add_metadata(name, data)
            w.finish()
        commit_atomic(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)
