"""The self-contained HTML report: verdict first, then episodes, figures, fit quality, input warnings and
how the run was made. Figures are embedded; every string read from a log or a file is escaped."""

from __future__ import annotations

import base64
import platform

from ..model.windfit import form_phrase
from ..safetext import for_html
from ..timewindow import utc_text as _utc

FIGURE_CAPTIONS = {
    "residual": "Each detection window's residual peak against the alarm level (log scale), and the sequential "
                "test of a thruster's loss against its limit where the method runs it, episodes shaded; on logs up "
                "to two hours also the residual in consecutive windows against the threshold.",
    "zooms": "Zooms around each episode's detection and around the worst stretch outside the episodes: residual "
             "against threshold, position off the setpoint, heading, thruster commands.",
    "probabilities": "Isolation probabilities per episode; colours are thruster groups.",
    "health": "Thruster health: each thruster's share of its command delivered, relative to the log's calibration "
              "(mean over the log with one standard error; grey: losses detection could have missed at the load "
              "it carried), and its expected value through the log.",
    "thrust": "Commanded thrust of every thruster; those an episode found (a thruster, or a group) thick.",
    "capability": "DP capability from the voyage itself: for each direction the wind comes from, the highest wind "
                  "speed the thrusters could hold against with the voyage's current and drift (its median load), "
                  "intact, with the worst single thruster lost and with each episode's failure; beside it the "
                  "reserve through the log (1 = just enough).",
    "track": "Measured track and heading, with the model's heading per window.",
    "windfit": "Wind coefficient curves used by the model: fit with 2-sigma band inside the covered angles, "
               "prior outside.",
    "validation": "Model validation (as the paper's Fig. 4b): the fitted model, started from the measured state "
                  "at each window, against the measured trajectory on the held-back part of the calibration span.",
}

CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:2em auto;max-width:1150px;color:#222}
h1{font-size:1.5em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:1.6em}
.verdict{padding:1em 1.2em;border-radius:6px;font-size:1.1em}
.fail{background:#fde8e8;border-left:6px solid #c0392b}.ok{background:#e8f6ea;border-left:6px solid #27ae60}
.warn{background:#fff6e0;border-left:6px solid #e6a100;padding:.6em 1em}
table{border-collapse:collapse;margin:.6em 0}td,th{border:1px solid #ccc;padding:.3em .6em;text-align:left}
th{background:#f3f3f3}figure{margin:1em 0}figure img{max-width:100%}figcaption{color:#555;font-size:.9em}
code{background:#f3f3f3;padding:0 .2em}
"""



def _group_cell(e: dict) -> str:
    """The group column: the decided group and its probability, or that none was decided."""
    if not e.get("group"):
        return "undecided"
    return f"{_e(e['group'])} ({e.get('group_probability') or 0:.2f})"

def _e(x) -> str:
    return for_html(x)


def _sentence(text: str) -> str:
    """`text` with its first letter upper case (str.capitalize would lower the rest)."""
    return text[:1].upper() + text[1:]


def _judged(summary: dict) -> str:
    """The span of a --from/--to run, in seconds and UTC, escaped."""
    win, start = summary["window"], summary["start_ns"]
    return (f"{win['from_s']:.0f} s ({_e(_utc(start, win['from_s']))}) to {win['to_s']:.0f} s "
            f"({_e(_utc(start, win['to_s']))})")


def _when(summary: dict, t_s: float, digits: str) -> str:
    """A time of the log as HTML: seconds from its start, and its UTC beneath."""
    return f"{t_s:{digits}} s<br><small>{_e(_utc(summary['start_ns'], t_s))}</small>"




def render(summary: dict, verdict: str, figures: dict[str, bytes], command: str, input_sha256: str) -> str:
    """The whole page as one string."""
    eps = summary["episodes"]
    klass = "fail" if eps else "ok"
    parts = [
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
        "<meta http-equiv='Content-Security-Policy' content=\"default-src 'none'; img-src data:; "
        "style-src 'unsafe-inline'\">",
        f"<title>dpfdi-batch: {_e(summary['input'])}</title><style>{CSS}</style></head><body>",
        f"<h1>Thruster failure analysis of <code>{_e(summary['input'])}</code></h1>",
        f"<p>Vessel <b>{_e(summary['vessel'])}</b> ({_e(summary['vessel_source'])}); log starts "
        f"{_e(_utc(summary['start_ns'], 0.0))}, {summary['duration_s']:.0f} s long; method "
        f"<b>{_e(summary['method'])}</b>"
        + (f" (processing pipeline {_e(summary['processing']['name'])})" if summary.get("processing") else "")
        + (f"; judged only from {_judged(summary)}, "
           f"calibrated on {summary['window']['calibrated_on_s'][0]:.0f} to "
           f"{summary['window']['calibrated_on_s'][1]:.0f} s" if summary.get("window") else "") + ".</p>",
        f"<div id='verdict' class='verdict {klass}'>{_e(verdict)}</div>",
    ]
    if summary["status"] == "degraded":
        parts.append("<p class='warn'><b>Input degraded.</b> See the warnings below.</p>")
    parts.append("<h2>Episodes</h2>")
    if not eps:
        parts.append("<p>No episode: the healthy model explained every window.</p>")
    else:
        parts.append("<table><tr><th>#</th><th>onset (interval)</th><th>detected</th><th>ended</th><th>thruster</th>"
                     "<th>group (p)</th><th>effectiveness</th><th>most likely</th></tr>")
        for k, e in enumerate(eps, 1):
            top = sorted(e["probabilities"].items(), key=lambda kv: -kv[1])[:3]
            eff = "-" if e["effectiveness"] is None else f"{e['effectiveness']:.0%}"
            ended = "ongoing at end of log" if e["ended_at_s"] is None else _when(summary, e["ended_at_s"], ".1f")
            onset = "-" if e.get("onset_s") is None else (
                f"{_when(summary, e['onset_s'], '.0f')}<br><small>({e['onset_interval_s'][0]:.0f} to "
                f"{e['onset_interval_s'][1]:.0f} s)</small>")
            parts.append(
                f"<tr><td>{k}</td><td>{onset}</td><td>{e['detected_at_s']:.1f} s<br>"
                f"<small>{_e(_utc(summary['start_ns'], e['detected_at_s']))}"
                f"{'<br>by ' + _e(e['alarm']) if e.get('alarm') else ''}</small></td><td>{ended}</td>"
                f"<td>{_e(e['thruster'] or 'undecided')}</td>"
                f"<td>{_group_cell(e)}</td><td>{_e(eff)}</td>"
                f"<td>{_e(', '.join(f'{n} {p:.2f}' for n, p in top))}</td></tr>")
        parts.append("</table>")
        for k, e in enumerate(eps, 1):
            if e.get("caveats"):
                parts.append(f"<p><b>What else could explain episode {k}:</b></p><ul>"
                             + "".join(f"<li>{_e(c)}</li>" for c in e["caveats"]) + "</ul>")
    parts += _transients_table(summary)
    parts += _health_table(summary)
    parts += _reserve_table(summary)
    parts.append("<h2>Evidence</h2>")
    for key, png in figures.items():
        caption = FIGURE_CAPTIONS.get(key) or (
            f"Episode {key[6:]}: counterfactual replay from the estimated onset: the measured track and heading "
            "beside the model run without re-initialising for the healthy vessel and each candidate failure (the "
            "position-space view of the paper's Fig. 6); residual index = mean residual over the replay."
            if key.startswith("replay") else f"Episode {key[5:]}: residual of each single-thruster failure mode.")
        data = base64.b64encode(png).decode()
        parts.append(f"<figure id='fig-{_e(key)}'><img alt='{_e(caption)}' src='data:image/png;base64,{data}'>"
                     f"<figcaption>{_e(caption)}</figcaption></figure>")
    parts.append("<h2>Model and fit quality</h2>")
    th = summary["threshold"]
    parts.append(f"<p>Threshold: mu = {th['mu']:.3f} m, sigma = {th['sigma']:.3f} m, k = {th['k']:.2f}, "
                 f"delta = {th['delta']:.3f} m at the end of a window; {_e(_calibration_text(summary))}.</p>")
    wf = summary.get("wind_fit")
    if wf:
        flags = "; ".join(wf["flags"]) or "none"
        reuse = ""
        if "good" in wf:
            reuse = (f" Reusable as a later voyage's prior: {'yes' if wf['good'] else 'no'} ({_e(wf['good_reason'])})"
                     + (f", saved to {_e(wf['stored_as'])}" if wf.get("stored_as") else "") + ".")
        form = form_phrase(wf.get("form", "fourier"), wf["order"])
        parts.append(f"<p>Wind fit: {_e(form)}, relative wind angles covered "
                     f"{wf['gamma_range_deg'][0]:.1f} to {wf['gamma_range_deg'][1]:.1f} deg, flags: {_e(flags)}. "
                     f"Prior (used outside the covered range): {_e(wf.get('prior', ''))}.{reuse} "
                     f"Curves the model used: {_e(summary.get('wind_curves_used', ''))}.</p>")
    val = summary.get("validation")
    if val:
        parts.append(f"<p>Validation on the held-back part ({val['windows']} windows): position error RMS "
                     f"{val['position_rms_m']:.2f} m (max {val['position_max_m']:.2f} m), heading error RMS "
                     f"{val['heading_rms_deg']:.2f} deg (max {val['heading_max_deg']:.2f} deg).</p>")
    elif summary.get("validation_note"):
        parts.append(f"<p class=\"warn\"><strong>Model not validated.</strong> "
                     f"{_e(_sentence(summary['validation_note'].removeprefix('not validated: ')))}.</p>")
    parts.append("<h2>Input warnings</h2>")
    if summary["warnings"]:
        parts.append("<ul>" + "".join(f"<li>{_e(w)}</li>" for w in summary["warnings"]) + "</ul>")
    else:
        parts.append("<p>None.</p>")
    params = ", ".join(f"{k} = {v}" for k, v in summary["parameters"].items())
    parts += [
        "<h2>How this run was made</h2><table>",
        f"<tr><th>command</th><td><code>{_e(command)}</code></td></tr>",
        f"<tr><th>tool</th><td>dpfdi-batch {_e(summary['tool_version'])}, "
        f"Python {_e(platform.python_version())}</td></tr>",
        f"<tr><th>input SHA-256</th><td><code>{_e(input_sha256)}</code></td></tr>",
        f"<tr><th>logger mapping</th><td>{_e(summary['pipeline'])}; velocity {_e(summary['velocity_source'])}"
        "</td></tr>",
        *_processing_row(summary.get("processing")),
        f"<tr><th>parameters</th><td>{_e(params)}</td></tr>",
        f"<tr><th>probabilities</th><td>{_e(summary['probabilities_kind'])}</td></tr></table>",
        "</body></html>",
    ]
    return "\n".join(parts)


def _processing_row(processing: dict | None) -> list[str]:
    """The processing pipeline the run used (name, file, sha256), where the summary records one."""
    if not processing:
        return []
    return [f"<tr><th>processing pipeline</th><td>{_e(processing.get('name', ''))} "
            f"({_e(processing.get('file', ''))}, SHA-256 <code>{_e(processing.get('sha256', ''))}</code>)</td></tr>"]


def _transients_table(summary: dict) -> list[str]:
    """Confirmed alarms over too soon to be episodes (min_duration_s): where a short trip would be."""
    short = summary.get("transients")
    if not short:
        return []
    least = (summary.get("parameters") or {}).get("min_duration_s", 0.0)
    rows = ["<h3>Shorter alarms, not reported as episodes</h3>",
            f"<p>Confirmed as thruster failures, but over within {least:.0f} s of their detection (the method's "
            "least episode length): a passing disturbance such as wave drift, or a thruster that tripped and came "
            "back that soon.</p>",
            "<table><tr><th>detected</th><th>ended</th><th>group (p)</th><th>thruster</th><th>effectiveness</th>"
            "<th>misfit explained</th></tr>"]
    for e in short:
        eff = "-" if e["effectiveness"] is None else f"{e['effectiveness']:.0%}"
        rows.append(f"<tr><td>{e['detected_at_s']:.1f} s<br><small>{_e(_utc(summary['start_ns'], e['detected_at_s']))}"
                    f"</small></td><td>{_when(summary, e['ended_at_s'], '.1f')}</td><td>{_group_cell(e)}"
                    f"</td><td>{_e(e['thruster'] or 'undecided')}</td>"
                    f"<td>{_e(eff)}</td><td>{e['explained']:.0%}</td></tr>")
    rows.append("</table>")
    return rows


def _health_table(summary: dict) -> list[str]:
    """Thruster health as a table: effectiveness, its standard error, load and the loss detection could miss."""
    health = summary.get("thruster_health")
    if not health:
        return []
    rows = ["<h2>Thruster health</h2>", f"<p>{_e(summary.get('thruster_health_basis', ''))}.</p>",
            "<table><tr><th>thruster</th><th>effectiveness</th><th>standard error</th><th>load</th>"
            "<th>smallest loss detection would see</th></tr>"]
    for name, h in health.items():
        d = h.get("detectable_loss")
        seen = ("-" if d is None else "none: even its total loss would pass unseen" if d >= 1.0
                else f"a loss of {d:.0%} of its command")
        rows.append(f"<tr><td>{_e(name)}</td><td>{h['effectiveness']:.0%}</td><td>{h['stderr']:.0%}</td>"
                    f"<td>{h['load']:.0%}</td><td>{_e(seen)}</td></tr>")
    rows.append("</table>")
    return rows + _baseline_table(summary.get("thruster_health_baseline"))


def _reserve_table(summary: dict) -> list[str]:
    """The station-keeping reserve over the log and at each episode, where the summary has it."""
    reserve = summary.get("reserve")
    if not reserve:
        return []
    rows = ["<h2>Station-keeping reserve</h2>", f"<p>{_e(reserve.get('basis', ''))}.</p>",
            "<table><tr><th>case</th><th>lowest</th><th>median</th></tr>"]
    worst = reserve.get("worst_single_failure") or {}
    for label, r in (("intact", reserve.get("intact")),
                     ("each thruster at its effectiveness over the log", reserve.get("as_estimated")),
                     (f"worst single failure ({worst.get('thruster')} lost)", worst)):
        if r and r.get("min") is not None:
            rows.append(f"<tr><td>{_e(label)}</td><td>{r['min']:.2f}x</td><td>{r['median']:.2f}x</td></tr>")
    for k, e in enumerate(summary["episodes"], 1):
        if e.get("reserve_after") is not None:
            lost = (e["reserve_after_lost"] if e.get("thruster") else
                    f"{e['group']} group (as {e['reserve_after_lost']}, the worse case)")
            rows.append(f"<tr><td>episode {k}: just before the onset, intact / with {_e(lost)} "
                        f"as estimated</td><td colspan='2'>{e['reserve_before']:.2f}x / {e['reserve_after']:.2f}x"
                        f"{' (could not hold)' if e['reserve_after'] < 1 else ''}</td></tr>")
    rows.append("</table>")
    return rows


def _baseline_table(base: dict | None) -> list[str]:
    """Each group's effectiveness against the vessel's baseline voyage, where the summary has one."""
    if not base:
        return []
    rows = [f"<h3>Against the vessel's baseline: {_e(base.get('voyage'))}</h3>", f"<p>{_e(base.get('basis'))}; "
            f"wind curves from {_e(base.get('fit'))}.</p>"]
    if base.get("not_estimated"):
        rows.append(f"<p>Not estimated: {_e(base['not_estimated'])}.</p>")
    rows.append("<table><tr><th>group</th><th>thrusters</th><th>effectiveness</th><th>standard error</th>"
                "<th>load</th></tr>")
    for g, v in base.get("groups", {}).items():
        eff = "-" if v.get("effectiveness") is None else f"{v['effectiveness']:.0%}"
        se = "-" if v.get("stderr") is None else f"{v['stderr']:.0%}"
        load = "-" if v.get("load") is None else f"{v['load']:.0%}"
        rows.append(f"<tr><td>{_e(g)}</td><td>{_e(', '.join(v.get('thrusters', [])))}</td><td>{eff}</td>"
                    f"<td>{se}</td><td>{load}</td></tr>")
    rows.append("</table>")
    return rows


def _calibration_text(summary: dict) -> str:
    cal = summary.get("calibration", {})
    if cal.get("mode") != "whole":
        return f"calibration span 0 to {summary['calibration_end_s']:.0f} s, taken as fault-free"
    return (f"calibrated on the whole log ({cal['windows']} windows, {cal['trimmed']} over the threshold left out, "
            f"{cal['excluded_s']:.0f} s of episodes left out in the second pass)")
