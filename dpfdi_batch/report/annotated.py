"""The annotated MCAP: every original schema, channel, message, attachment and metadata record of the input,
plus the analysis under /dpfdi/ (residual and threshold, window verdicts, predicted pose, mode residuals,
episodes as foxglove.Log) and the report and summary as attachments."""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import polars as pl

from ..fdi.analysis import Analysis
from ..fdi.evidence import Evidence
from ..logio.copying import CopyPlan, copy_log
from ..logio.records import Payloads, RecordWriter, concat_payloads
from ..logio.writer import atomic_output, commit_atomic
from ..resources import schema_text
from .culprit import culprit

LOG_LEVEL = {"INFO": 2, "WARNING": 3, "ERROR": 4}


def _finite(x) -> float:
    return round(float(x), 6) if np.isfinite(x) else 0.0


MESSAGES_PER_CALL = 500_000  # /dpfdi/ messages formatted and packed at a time: a week's are never all held


@dataclass(frozen=True)
class NewTopic:
    """The messages of one /dpfdi/ topic: log times (ns) in time order, and `payloads_of(idx)` the payloads of
    messages `idx` (formatted when asked, so that a long log's are made a block at a time)."""

    topic: str
    log_time_ns: np.ndarray
    payloads_of: Callable[[np.ndarray], Payloads]


def _ndjson(columns: dict[str, np.ndarray]) -> Payloads:
    """One JSON object per row, formatted by polars in one call (a million rows in about a second)."""
    return Payloads.from_lines(pl.DataFrame(columns).write_ndjson().encode())


def _rows(columns: dict[str, np.ndarray]) -> Callable[[np.ndarray], Payloads]:
    """The payloads of rows `idx` of `columns`, each row a JSON object (`_ndjson`), made when asked."""
    return lambda idx: _ndjson({name: values[idx] for name, values in columns.items()})


def analysis_topics(analysis: Analysis, ev: Evidence) -> list[NewTopic]:
    """Every new message, by topic: the per-sample residual and prediction, window verdicts, mode residuals
    after each detection and the episodes as foxglove.Log lines."""
    voy = analysis.voyage
    ns = voy.start_ns + np.round(voy.t_s * 1e9).astype(np.int64)
    ok = np.flatnonzero(np.isfinite(ev.residual) & np.isfinite(ev.limit) & (ev.limit > 0))
    r, lim, p = ev.residual[ok], ev.limit[ok], ev.predicted[ok]
    out = [NewTopic("/dpfdi/residual", ns[ok], _rows({
        "r_m": np.round(r, 4), "limit_m": np.round(lim, 4), "ratio": np.round(r / lim, 4),
        "window_start_s": np.round(ev.window_start_s[ok], 1)})),
        NewTopic("/dpfdi/prediction", ns[ok], _rows({
            "x": np.round(p[:, 0], 4), "y": np.round(p[:, 1], 4), "psi": np.round(p[:, 2], 6)}))]
    v = analysis.verdicts
    out.append(NewTopic("/dpfdi/window", ns[v.starts], Payloads.of([json.dumps({
        "start_s": round(float(voy.t_s[s]), 3), "ratio_max": _finite(v.ratio_max[k]),
        "alarm": bool(v.ratio_max[k] > 1.0), "bias_x_n": _finite(v.bias[k][0]), "bias_y_n": _finite(v.bias[k][1]),
        "bias_n_nm": _finite(v.bias[k][2])}).encode() for k, s in enumerate(v.starts.tolist())]).take))
    names = voy.vessel.names
    modes: list[tuple[int, bytes]] = []
    logs: list[tuple[int, bytes]] = []
    for k, e in enumerate(analysis.episodes, 1):
        iso = e.isolation
        t0 = voy.start_ns + int(round(e.detected_at_s * 1e9))
        for j, off in enumerate(iso.t_offsets_s.tolist()):
            res = {n: round(float(iso.mode_residuals[i, j]), 4) for i, n in enumerate(names)}
            modes.append((t0 + int(round(off * 1e9)),
                          json.dumps({"episode": k, "offset_s": off, "residual_m": res}).encode()))
        who = culprit(e.thruster, e.group, e.probabilities)
        eff = "" if e.effectiveness is None else f", delivering about {e.effectiveness:.0%}"
        group = f"group {e.group} p = {e.group_probability:.2f}" if e.group else "no group decided"
        text = f"episode {k}: {who} failed (p = {max(e.probabilities.values()):.2f}, {group}{eff})"
        logs.append((t0, _log(t0, "ERROR", text)))
        if e.ended_at_s is not None:
            t1 = voy.start_ns + int(round(e.ended_at_s * 1e9))
            logs.append((t1, _log(t1, "INFO", f"episode {k} ended: the healthy model fits again")))
    for topic, items in (("/dpfdi/mode_residual", modes), ("/dpfdi/episodes", logs)):
        items.sort(key=lambda m: m[0])
        out.append(NewTopic(topic, np.array([t for t, _ in items], dtype=np.int64),
                            Payloads.of([d for _, d in items]).take))
    return out


def _block_payloads(topics: list[NewTopic], which: np.ndarray, index: np.ndarray) -> Payloads:
    """The payloads of messages (topic `which`, its message `index`), in that order: each topic's made at once."""
    parts, pos, made = [], np.empty(len(which), dtype=np.int64), 0
    for i, topic in enumerate(topics):
        mine = np.flatnonzero(which == i)
        parts.append(topic.payloads_of(index[mine]))
        pos[mine] = made + np.arange(len(mine))
        made += len(mine)
    return concat_payloads(parts).take(pos)


def _log(t_ns: int, level: str, message: str) -> bytes:
    return json.dumps({"timestamp": {"sec": t_ns // 1_000_000_000, "nsec": t_ns % 1_000_000_000},
                       "level": LOG_LEVEL[level], "message": message, "name": "dpfdi-batch", "file": "", "line": 0
                       }).encode()


NEW_TOPICS = {"/dpfdi/residual": "dpfdi.Residual", "/dpfdi/prediction": "dpfdi.VesselPose",
              "/dpfdi/window": "dpfdi.WindowVerdict", "/dpfdi/mode_residual": "dpfdi.ModeResidual",
              "/dpfdi/episodes": "foxglove.Log"}


def write_annotated(source: Path, out: Path, plan: CopyPlan, analysis: Analysis, ev: Evidence,
                    metadata: dict[str, dict[str, str]], attachments: dict[str, tuple[str, bytes]]) -> None:
    """Copy `source` into `out` (atomically) by `plan` (see `plan_copy`), with the analysis added under /dpfdi/
    in new chunks, then the report and summary as attachments and the analysis metadata."""
    topics = analysis_topics(analysis, ev)

    def add(w: RecordWriter) -> None:
        schema = {name: w.add_schema(name, "jsonschema", schema_text(name).encode())
                  for name in dict.fromkeys(NEW_TOPICS.values())}
        channel = np.array([w.add_channel(t.topic, "json", schema[NEW_TOPICS[t.topic]], {}) for t in topics])
        which = np.concatenate([np.full(len(t.log_time_ns), i) for i, t in enumerate(topics)])
        index = np.concatenate([np.arange(len(t.log_time_ns)) for t in topics])
        times = np.concatenate([t.log_time_ns for t in topics])
        order = np.lexsort((index, which, times))
        for lo in range(0, len(order), MESSAGES_PER_CALL):  # in time order, a block of messages at a time
            sel = order[lo: lo + MESSAGES_PER_CALL]
            w.add_messages(channel[which[sel]], index[sel], times[sel], times[sel],
                           _block_payloads(topics, which[sel], index[sel]))
        t_att = analysis.voyage.start_ns
        for name, (media, data) in attachments.items():
            w.add_attachment(name, media, data, t_att, t_att)
        for name, data in metadata.items():
            w.add_metadata(name, data)

    tmp = atomic_output(out)
    try:
        with open(tmp, "wb") as fh:
            copy_log(source, fh, plan, add)
        commit_atomic(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)
