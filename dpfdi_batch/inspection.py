"""Human-readable views of a log and of its wind fit, for the `inspect` and `fit-wind` commands."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import polars as pl

from .errors import DpfdiError, LogReadError
from .fdi.calibration import calibrate_voyage
from .fdi.methods import DEFAULT
from .ingest import build_voyage, detect_pipeline, load_pipeline
from .ingest.pipeline import builtin_wants
from .ingest.resample import invalid_spans
from .logio.reader import read_log
from .model.windcoef import Blendermann
from .model.windfit import WIND_FORMS, form_phrase
from .model.windstore import fit_document, save_voyage_fit
from .runner import resolve_vessel
from .safetext import for_terminal


def _shown(value) -> str:
    shown = repr(value)
    return shown[:40] + "..." if len(shown) > 40 else shown


def _leaves(name: str, dtype, value) -> list[str]:
    """A field as a pipeline names it, with its type and value; a message inside an array by its element path
    (`transforms[i].child_frame_id`, the value that of the first element), nested arrays likewise."""
    if isinstance(dtype, pl.Struct):
        return [leaf for f in dtype.fields
                for leaf in _leaves(f"{name}.{f.name}", f.dtype, None if value is None else value.get(f.name))]
    if isinstance(dtype, pl.List) and isinstance(dtype.inner, (pl.Struct, pl.List)):
        count = "none" if not value else len(value)
        inner = _leaves(f"{name}[i]", dtype.inner, value[0] if value else None)
        return [f"{name} (array of {'messages' if isinstance(dtype.inner, pl.Struct) else 'arrays'}, {count} in "
                f"the first message; [i] from 0, or [field=value])", *inner]
    return [f"{name} ({dtype}) = {_shown(value)}"]


def _fields(frame) -> str:
    """The field paths of a topic as a pipeline file names them (dotted for nested messages, with [i] into arrays
    of messages), with their types and the first message's values, so a pipeline can be written from what
    `inspect` prints."""
    if not frame.width:
        return "none"
    first = frame.row(0)
    return "; ".join(leaf for name, dtype, value in zip(frame.columns, frame.dtypes, first, strict=True)
                     for leaf in _leaves(name, dtype, value))


def describe(log: Path, vessel_path: Path | None, pipeline: str | None) -> str:
    raw = read_log(log)
    vessel, source = resolve_vessel(raw, vessel_path)
    pipe = load_pipeline(pipeline) if pipeline else detect_pipeline(raw.seen_topics)
    lines = [f"{raw.path} ({raw.size_bytes / 1e6:.1f} MB, {'complete' if raw.complete else 'INCOMPLETE'})",
             f"style: {pipe.name if pipe else 'unknown (no pipeline matches; pass --pipeline)'}",
             f"vessel: {vessel.name} from {source}, {len(vessel.thrusters)} thrusters",
             f"duration: {(raw.end_ns - raw.start_ns) / 1e9:.1f} s from log time {raw.start_ns} ns",
             "topics:"]
    for t in sorted(raw.topics.values(), key=lambda t: t.topic):
        times = np.sort(t.log_time_ns)
        span = (times[-1] - times[0]) / 1e9 if t.count > 1 else 0.0
        rate = (t.count - 1) / span if span > 0 else 0.0
        lines.append(f"  {t.topic:<34} {t.schema_name:<24} {t.message_encoding:<8} {t.count:>8} msgs {rate:7.2f} Hz")
        lines.append(f"    fields: {_fields(t.frame)}")
        for name, why in t.left_out.items():
            lines.append(f"    left out: {name}: it {why}")
    for topic, why in sorted(raw.undecodable.items()):
        lines.append(f"  {topic:<34} not decoded: {why}")
    warnings = list(raw.warnings)
    voyage = None
    if pipe is not None:
        try:
            voyage = build_voyage(raw, vessel, pipe)
        except LogReadError as err:  # inspect describes the log even where the analysis could not use it
            lines.append(f"cannot be analysed as it is: {err}")
    if voyage is not None:
        warnings = list(voyage.warnings)
        spans = invalid_spans(voyage.t_s, voyage.valid)
        lines.append(f"grid: {voyage.rate_hz:g} Hz, {voyage.frame.height} samples, velocity {voyage.velocity_source}, "
                     f"{voyage.valid.mean():.1%} usable")
        for a, b in spans[:10]:
            lines.append(f"  unusable {a:9.1f} .. {b:9.1f} s")
        if len(spans) > 10:
            lines.append(f"  ... and {len(spans) - 10} more unusable spans")
    lines.append("warnings:" if warnings else "warnings: none")
    lines += [f"  - {w}" for w in warnings]
    return "\n".join(for_terminal(line) for line in lines)  # each line's log strings escaped, newlines among them


def wind_fit_report(log: Path, vessel_path: Path | None, pipeline: str | None, span_s: float,
                    out: Path | None, store: Path | None = None, form: str = DEFAULT.wind.form) -> str:
    if form not in WIND_FORMS:
        raise DpfdiError(f"unknown wind curve form {form!r}: one of {', '.join(WIND_FORMS)}")
    pipe = load_pipeline(pipeline) if pipeline else None
    raw = read_log(log, pipe.wants() if pipe else builtin_wants())  # the fit reads what the analysis reads
    vessel, source = resolve_vessel(raw, vessel_path)
    voyage = build_voyage(raw, vessel, pipe)
    config = replace(DEFAULT, calibration="leading", calibration_s=span_s, wind=replace(DEFAULT.wind, form=form),
                     glr_ratio=0.0, slow_glr_ratio=0.0)  # the sequential tests are detection's, not the fit's
    cal = calibrate_voyage(voyage, config)  # the fit and its validation: no detection needed
    fit, val = cal.fit, cal.validation
    g = np.deg2rad(np.linspace(fit.gamma_range_deg_[0], fit.gamma_range_deg_[1], 5))
    c, sd = fit.curve_(g), fit.coefficient_std(g)
    prior = Blendermann(frontal_area_m2=vessel.frontal_area_m2, lateral_area_m2=vessel.lateral_area_m2)(g)
    lines = [f"wind fit of {log} ({vessel.name} from {source})",
             f"fit span {fit.span_s_[0]:.0f}..{fit.span_s_[1]:.0f} s, {fit.n_samples_} averaged samples, "
             + form_phrase(form, fit.curve_.fitted.order),
             f"relative wind angle covered: {fit.gamma_range_deg_[0]:.1f} .. {fit.gamma_range_deg_[1]:.1f} deg "
             "(outside it the curves blend to the Blendermann prior)",
             "  gamma_deg    C_X (+-se)        C_Y (+-se)        C_N (+-se)      prior C_X   C_Y    C_N"]
    for i, gi in enumerate(np.rad2deg(g)):
        lines.append(f"  {gi:8.1f}  " + "  ".join(f"{c[i, j]:7.3f} ({sd[i, j]:.3f})" for j in range(3))
                     + "   " + " ".join(f"{prior[i, j]:6.3f}" for j in range(3)))
    if len(fit.bias_n_):
        lines.append("bias force per segment (body X N, Y N, N N m): "
                     + "; ".join(", ".join(f"{v:.0f}" for v in b) for b in fit.bias_n_))
    if val is not None:
        lines.append(f"validation on the held-back part ({val.windows} windows of {config.window_s:.0f} s): "
                     f"position RMS {val.position_rms_m:.2f} m (max {val.position_max_m:.2f}), heading RMS "
                     f"{val.heading_rms_deg:.2f} deg (max {val.heading_max_deg:.2f})")
    lines.append("flags: " + ("; ".join(fit.flags_) if fit.flags_ else "none: the fit can be trusted"))
    doc = fit_document(fit, val, config.wind, vessel.name, Path(log).name, voyage.start_ns)
    lines.append(f"reusable as a later voyage's prior: {'yes' if doc['good'] else 'no'} ({doc['good_reason']})")
    beside, stored = save_voyage_fit(doc, Path(log).stem, out, store)
    if beside is not None:
        lines.append(f"saved {beside}")
    if stored is not None:
        lines.append(f"added to the wind store: {stored}")
    return "\n".join(for_terminal(line) for line in lines)
