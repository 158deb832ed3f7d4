"""The machine-readable result (contract section 3): `<stem>.summary.json`."""

from __future__ import annotations

import json
import math
from dataclasses import asdict

import numpy as np

from .. import __version__
from ..fdi.analysis import Analysis
from ..fdi.baseline import BASIS as BASELINE_BASIS
from ..fdi.baseline import BaselineHealth
from ..fdi.explain import caveats
from ..fdi.health import BASIS as HEALTH_BASIS
from ..model.capability import RESERVE_CAP
from ..model.windstore import STORE_PRIOR
from ..timewindow import utc_text
from .culprit import culprit

FORMAT = "dpfdi.summary/1"


def _num(x: float | None, digits: int = 6) -> float | None:
    if x is None or not math.isfinite(x):
        return None
    return round(float(x), digits)


def probabilities_kind(analysis: Analysis) -> str:
    if analysis.method.isolation == "paper":
        return "paper: P_i = 1 - s_i / sum(s), divided by N - 1"
    return "posterior over thrusters from the misfit of each thruster's best effectiveness (uniform prior)"


def build_summary(analysis: Analysis, input_name: str, vessel_source: str, baseline: dict | None = None) -> dict:
    """The summary document; required keys first, then what an investigator also needs. `baseline` says which
    voyage's wind curves `analysis.baseline` was measured with (voyage, log_start_ns, fit)."""
    voyage = analysis.voyage
    warnings = list(analysis.warnings)
    th = analysis.threshold
    episodes = []
    for k, e in enumerate(analysis.episodes):
        episodes.append({
            "detected_at_s": _num(e.detected_at_s, 3),
            "ended_at_s": _num(e.ended_at_s, 3),
            "thruster": e.thruster,
            "group": e.group,
            "probabilities": {k: _num(v) for k, v in e.probabilities.items()},
            "effectiveness": _num(e.effectiveness, 3),
            **({} if e.onset_s is None else {"onset_s": _num(e.onset_s, 3),
                                             "onset_interval_s": [_num(x, 3) for x in e.onset_interval_s]}),
            "group_probability": _num(e.group_probability),
            "alarm": e.span.alarm,  # what raised it (fdi.detection.ALARMS)
            "score": {k: _num(v) for k, v in zip(voyage.vessel.names, e.isolation.score, strict=True)},
            "healthy_score": _num(e.isolation.healthy_score),
            "caveats": caveats(analysis, k),  # what else could explain it, measured on the episode
            **_episode_reserve(analysis, k),
        })
    fit = analysis.fit
    doc = {
        "format": FORMAT,
        "input": input_name,
        "vessel": voyage.vessel.name,
        "start_ns": int(voyage.start_ns),
        "duration_s": _num(voyage.duration_s, 3),
        "status": "degraded" if warnings else "ok",
        "warnings": warnings,
        "threshold": {"k": _num(th.k), "mu": _num(th.mu), "sigma": _num(th.sigma), "delta": _num(th.delta)},
        "episodes": episodes,
        # Confirmed alarms over within min_duration_s of their detection: not episodes, listed so an investigator
        # sees a thruster that tripped and came back that soon (or a disturbance that passed)
        "transients": [{"detected_at_s": _num(e.detected_at_s, 3), "ended_at_s": _num(e.ended_at_s, 3),
                        "group": e.group, "group_probability": _num(e.group_probability), "thruster": e.thruster,
                        "effectiveness": _num(e.effectiveness, 3), "explained": _num(e.isolation.explained, 3)}
                       for e in analysis.transients],
        "method": analysis.method.name,
        "parameters": asdict(analysis.method),  # every field of the method: a run can be repeated from it
        "probabilities_kind": probabilities_kind(analysis),
        "tool_version": __version__,
        "vessel_source": vessel_source,
        "pipeline": voyage.pipeline,
        "velocity_source": voyage.velocity_source,
        "calibration_end_s": _num(analysis.calibration_end_s, 3),
        **({} if analysis.calibration is None else {"calibration": {
            "mode": analysis.method.calibration, "windows": analysis.calibration.windows,
            "trimmed": analysis.calibration.trimmed, "excluded_s": _num(analysis.calibration.excluded_s, 1)}}),
        "windows": {"count": len(analysis.verdicts.starts), "alarms": int(analysis.verdicts.alarm.sum())},
        "wind_curves_used": analysis.wind_curve_source,
    }
    if analysis.reserve is not None and (reserve := analysis.reserve.as_dict()):
        doc["reserve"] = reserve
    if analysis.health is not None:
        doc["thruster_health"] = analysis.health.as_dict()
        doc["thruster_health_basis"] = HEALTH_BASIS
    if analysis.baseline is not None and "thruster_health" in doc:
        for name, entry in doc["thruster_health"].items():
            eff, se = analysis.baseline.of_thruster(name)
            entry["baseline_effectiveness"], entry["baseline_stderr"] = _num(eff, 4), _num(se, 4)
        doc["thruster_health_baseline"] = baseline_record(analysis.baseline, baseline)
    if fit is not None:
        doc["wind_fit"] = {
            "form": fit.form_,
            "order": fit.curve_.fitted.order,
            "theta": [_num(v) for v in fit.curve_.fitted.theta],
            "theta_std": [_num(v) for v in fit.theta_std_],
            "gamma_range_deg": [_num(v, 2) for v in fit.gamma_range_deg_],
            "span_s": [_num(v, 2) for v in fit.span_s_],
            "flags": list(fit.flags_),
            "prior": fit.prior_source_,
            "bias_n": np.round(fit.bias_n_, 1).tolist(),
        }
    if analysis.validation is not None:
        val = analysis.validation
        doc["validation"] = {"windows": val.windows, "position_rms_m": _num(val.position_rms_m, 3),
                             "position_max_m": _num(val.position_max_m, 3),
                             "heading_rms_deg": _num(val.heading_rms_deg, 3),
                             "heading_max_deg": _num(val.heading_max_deg, 3)}
    elif analysis.calibration is not None and analysis.calibration.unvalidated:
        doc["validation_note"] = "not validated: " + analysis.calibration.unvalidated
    return doc


def _episode_reserve(analysis: Analysis, k: int) -> dict:
    """Episode k's `reserve_before` / `reserve_after` (contract 1.2) and which thruster `after` takes out."""
    if analysis.reserve is None:
        return {}
    r = analysis.reserve.episodes[k]
    return {"reserve_before": r.before, "reserve_after": r.after, "reserve_after_lost": r.lost}


def baseline_record(b: BaselineHealth, source: dict | None = None) -> dict:
    """The summary's `thruster_health_baseline`: which voyage's curves (`source`: voyage, log_start_ns, fit), the
    basis, each group's estimate, and the voyage's wind conditions; what a fleet history is made from."""
    return {
        **(source or {}), "basis": BASELINE_BASIS, "usable_s": _num(b.usable_s, 1),
        "groups": {g: {"thrusters": list(m), "effectiveness": _num(e, 4), "stderr": _num(s, 4), "load": _num(ld, 4)}
                   for g, m, e, s, ld in zip(b.groups, b.members, b.effectiveness, b.stderr, b.load, strict=True)},
        "conditions": {"wind_speed_mps": _num(b.wind_speed_mps, 3),
                       "wind_angle_deg": _num(float(np.rad2deg(b.wind_angle_rad)), 2)},
        **({"not_estimated": b.reason} if b.reason else {})}


def summary_bytes(doc: dict) -> bytes:
    """The summary as written: beside the outputs, inside the annotated MCAP, in the evidence bundle."""
    return (json.dumps(doc, indent=2) + "\n").encode()


def reserve_phrase(e: dict) -> str:
    """What was left after the episode's failure, against the load of the moment: '' where not computed."""
    after, lost = e.get("reserve_after"), e.get("reserve_after_lost")
    if after is None or lost is None:
        return ""
    eff = e.get("effectiveness") or 0.0
    state = "lost" if eff <= 0.05 else f"at {eff:.0%}"
    if e.get("thruster") is None:  # undecided: the group member whose loss leaves the less
        state += ", the worse case of its group,"
    held = "the thrusters could still hold" if after >= 1.0 else "the thrusters could hold only"
    more = " or more" if after >= RESERVE_CAP else ""
    return (f"; with {lost} {state} {held} {after:.1f}x{more} the load of the moment (intact "
            f"{e['reserve_before']:.1f}x)")


def _judged(win: dict, start_ns: int) -> str:
    return (f", judged from {win['from_s']:.0f} s to {win['to_s']:.0f} s, {utc_text(start_ns, win['from_s'])} to "
            f"{utc_text(start_ns, win['to_s'])}")


def verdict_text(doc: dict) -> str:
    """One paragraph for the terminal: what failed, when, how sure."""
    eps = doc["episodes"]
    win = doc.get("window")
    within = "" if not win else _judged(win, doc["start_ns"])
    head = f"{doc['input']} ({doc['vessel']}, {doc['duration_s']:.0f} s, method {doc['method']}{within}): "
    if not eps:
        text = head + "no thruster failure found."
    else:
        parts = []
        for e in eps:
            who = culprit(e["thruster"], e["group"], e["probabilities"])
            # undecided: the group's probability (the pair's sum), said so, not one thruster's; with no group
            # decided either, the candidates' own probabilities are in `who`
            said, p = (("p", e["probabilities"].get(e["thruster"], e.get("group_probability"))) if e["thruster"]
                       else ("the group's p", e.get("group_probability")) if e["group"] else (None, None))
            end = "to the end of the log" if e["ended_at_s"] is None else f"until {e['ended_at_s']:.0f} s"
            eff = "" if e["effectiveness"] is None else f"delivering about {e['effectiveness']:.0%} of command"
            how = ", ".join(x for x in (f"{said} = {p:.2f}" if said else "", eff) if x)
            parts.append(f"{who} from {e['detected_at_s']:.1f} s {end}" + (f" ({how})" if how else "")
                         + reserve_phrase(e))
        text = head + f"{len(eps)} episode(s): " + "; ".join(parts) + "."
    if doc.get("transients"):
        least = doc.get("parameters", {}).get("min_duration_s", 0.0)
        text += (f" {len(doc['transients'])} shorter alarm(s), over within {least:.0f} s: "
                 + "; ".join(f"{culprit(t['thruster'], t['group'], t.get('probabilities', {}))} at "
                             f"{t['detected_at_s']:.0f} s"
                             for t in doc["transients"])
                 + " (see `transients`).")
    if (reserve := doc.get("reserve")) and reserve.get("intact"):
        worst = reserve.get("worst_single_failure") or {}
        text += (f" Station-keeping reserve over the log: at least {reserve['intact']['min']:.1f}x the load intact"
                 + (f", {worst['min']:.1f}x with {worst['thruster']} lost" if worst.get("min") is not None else "")
                 + ".")
    prior = doc.get("wind_fit", {}).get("prior", "")
    if prior.startswith(STORE_PRIOR):
        text += f" Wind curves start from the {prior.rsplit(',', 1)[0]}."
    if doc.get("validation_note"):
        text += " Model not validated: no held-back window was free of episodes and gaps."
    if doc["status"] == "degraded":
        text += f" Input degraded: {len(doc['warnings'])} warning(s), see the summary."
    return text
