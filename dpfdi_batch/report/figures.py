"""PNG figures a DP engineer can read: units on every axis, legends, detections marked.

Plotting only: every number comes from an Analysis or Evidence computed elsewhere. matplotlib is imported
lazily (with the Agg backend), so the analysis path never pays for it.
"""

from __future__ import annotations

import io

import numpy as np

from ..fdi.analysis import Analysis
from ..fdi.evidence import Evidence
from ..fdi.health import episode_samples
from ..model.windfit import BLENDERMANN_PRIOR
from .culprit import culprit
from .decimate import extremes, minmax

LONG_LOG_S = 2 * 3600.0  # longer logs get an overview per window and zooms instead of every sample
ZOOM_S = 1200.0  # span of one zoom panel
MAX_ZOOMS = 4  # episodes zoomed into; the summary lists them all
VALIDATION_ZOOM = 12  # validation windows drawn in full
GROUP_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink",
                 "tab:gray", "tab:olive", "tab:cyan")


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display), imported on first use: the reports' and fleet charts' one
    way in."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def png_bytes(fig) -> bytes:
    """The figure as PNG bytes (110 dpi, tight), and closed."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    pyplot().close(fig)
    return buf.getvalue()


def _group_colours(groups) -> dict[str, str]:
    """One colour per thruster group, in the vessel file's order."""
    return {g: GROUP_COLOURS[i % len(GROUP_COLOURS)] for i, g in enumerate(dict.fromkeys(groups))}


def _shade_episodes(ax, analysis: Analysis, end_s: float) -> None:
    """Each episode shaded from its detection to its end, with the detection's line; and, where --from/--to set a
    window to judge, the log outside it greyed (calibrated on, not judged)."""
    if analysis.detect_between is not None:
        lo, hi = analysis.detect_between
        outside = [(a, b) for a, b in ((0.0, lo), (hi, end_s)) if b > a]
        for k, (a, b) in enumerate(outside):
            ax.axvspan(a, b, color="0.55", alpha=0.2, lw=0,
                       label="not judged (outside --from/--to)" if k == 0 else None)
    for k, e in enumerate(analysis.episodes):
        ax.axvspan(e.detected_at_s, e.ended_at_s if e.ended_at_s is not None else end_s, color="tab:red",
                   alpha=0.12, label="episode" if k == 0 else None)
        ax.axvline(e.detected_at_s, color="tab:red", lw=1.2, ls="--", label="detection" if k == 0 else None)


SEQUENTIAL_LINES = {"sequential test": ("tab:orange", "sequential test of a thruster's loss / its limit"),
                    "slow sequential test": ("tab:purple", "slow sequential test (low-passed, for seas) / its limit")}


LEGEND_HEADROOM = 400.0  # the top of the log-scale axis, over the data's: room for a legend of three rows


def overview_legend(ax):
    """The detection overview's legend (up to 7 entries: windows, both tests, alarm level, episode, detection, the
    judged window) in three rows in the headroom above the data."""
    return ax.legend(loc="upper left", fontsize=8, ncol=3)


def _window_peaks(ax, analysis: Analysis) -> None:
    """One point per detection window: its residual's peak over the threshold, the alarm level at 1."""
    v, t = analysis.verdicts, analysis.voyage.t_s
    ratio = np.where(np.isfinite(v.ratio_max), v.ratio_max, np.nan)
    ax.plot(t[v.starts], np.clip(ratio, 1e-2, None), lw=0.7, color="tab:blue",
            label=f"peak of r / threshold in each {analysis.method.window_s:.0f} s window")
    cal = analysis.calibration
    tests = cal.sequential_tests(analysis.method) if cal is not None and len(v.starts) else []
    for name, ev, limit, _config in tests:
        peak = np.maximum.reduceat(ev.statistic, v.starts) / limit  # the test's peak since each start
        color, label = SEQUENTIAL_LINES[name]
        ax.plot(t[v.starts], np.clip(peak, 1e-2, None), lw=0.7, color=color, label=label)
    ax.axhline(1.0, color="k", lw=1.0, ls=":", label="alarm level (residual at its threshold, test at its limit)")
    ax.set_yscale("log")
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo, hi * LEGEND_HEADROOM)  # the legend's rows sit above the data, not over it
    ax.set_ylabel("peak over its alarm level [-]")


def residual_figure(analysis: Analysis, ev: Evidence) -> bytes:
    """The night at a glance: each window's residual peak against the alarm level, episodes shaded; on a log of
    up to LONG_LOG_S also the residual against its threshold in consecutive windows (paper Fig. 5 and 8)."""
    plt = pyplot()
    end = float(ev.t_s[-1])
    detail = end <= LONG_LOG_S
    fig, axes = plt.subplots(2 if detail else 1, 1, figsize=(11, 6.4 if detail else 3.6), sharex=True, squeeze=False)
    top = axes[0, 0]
    _window_peaks(top, analysis)
    _shade_episodes(top, analysis, end)
    top.set_title(f"Detection over the whole log (method {analysis.method.name}): a line above 1 is over its limit"
                  + ("" if detail else "; the zoom figure shows the residual itself"))
    top.grid(alpha=0.3, which="both")
    overview_legend(top)
    if detail:
        ax = axes[1, 0]
        ax.plot(ev.t_s, ev.residual, lw=0.8, color="tab:blue", label=f"residual r ({analysis.method.residual})")
        ax.plot(ev.t_s, ev.limit, lw=1.0, color="k", ls=":", label="threshold")
        if analysis.method.calibration == "leading":  # the whole-log calibration has no span to show
            ax.axvspan(0, analysis.calibration_end_s, color="tab:green", alpha=0.08, label="calibration span")
        _shade_episodes(ax, analysis, end)
        ax.set_ylabel("residual r [m]")
        ax.set_title("Healthy-model residual in consecutive windows, re-initialised from the measured state")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left", fontsize=8, ncol=3)
    axes[-1, 0].set_xlabel("time since start of log [s]")
    fig.tight_layout()
    return png_bytes(fig)


def zoom_targets(analysis: Analysis, span_s: float = ZOOM_S) -> list[tuple[str, float, float]]:
    """(title, from, to) in seconds: around each episode's detection (the first MAX_ZOOMS) and around the
    worst window outside every episode, the stretch a false alarm would come from."""
    voy, v = analysis.voyage, analysis.verdicts
    end = voy.duration_s
    out = []
    for k, e in enumerate(analysis.episodes[:MAX_ZOOMS]):
        who = culprit(e.thruster, e.group, e.probabilities)
        out.append((f"episode {k + 1} ({who}), detected at {e.detected_at_s:.0f} s", e.detected_at_s))
    t0 = voy.t_s[v.starts]
    free = np.isfinite(v.ratio_max)
    for e in analysis.episodes:
        free &= ~((t0 + analysis.method.window_s >= e.detected_at_s - analysis.method.window_s)
                  & (t0 <= (e.ended_at_s if e.ended_at_s is not None else end)))
    if free.any():
        k = int(np.flatnonzero(free)[np.argmax(v.ratio_max[free])])
        out.append((f"worst stretch outside the episodes: peak {v.ratio_max[k]:.2f} x threshold at {t0[k]:.0f} s",
                    float(t0[k]) + analysis.method.window_s / 2))
    return [(title, max(0.0, c - span_s / 2), min(end, c + span_s / 2)) for title, c in out]


def zoom_figure(analysis: Analysis, ev: Evidence) -> bytes:
    """One row per zoom (see `zoom_targets`): residual against threshold, position off the setpoint (or off
    the median position), heading and the thruster commands, at full resolution."""
    plt = pyplot()
    voy = analysis.voyage
    targets = zoom_targets(analysis)
    t, eta, sp = voy.t_s, voy.eta, voy.setpoint
    ref = sp[:, :2] if sp is not None else np.nanmedian(eta[:, :2], axis=0)[None, :]
    ref_name = "setpoint" if sp is not None else "median position"
    fig, axes = plt.subplots(len(targets), 4, figsize=(16, 2.8 * len(targets)), squeeze=False)
    for row, (title, lo, hi) in enumerate(targets):
        sel = (t >= lo) & (t <= hi)
        a_r, a_p, a_h, a_t = axes[row]
        a_r.plot(t[sel], ev.residual[sel], lw=0.9, color="tab:blue", label="residual r")
        a_r.plot(t[sel], ev.limit[sel], lw=1.0, color="k", ls=":", label="threshold")
        a_r.set_ylabel("residual r [m]")
        off = eta[sel, :2] - (ref[sel] if len(ref) > 1 else ref)
        a_p.plot(t[sel], off[:, 0], lw=0.9, color="tab:blue", label=f"north off {ref_name}")
        a_p.plot(t[sel], off[:, 1], lw=0.9, color="tab:green", label=f"east off {ref_name}")
        a_p.set_ylabel("position offset [m]")
        a_h.plot(t[sel], np.rad2deg(eta[sel, 2]), lw=0.9, color="tab:blue", label="measured heading")
        a_h.plot(t[sel], np.rad2deg(ev.predicted[sel, 2]), lw=0.9, color="tab:orange", label="model, per window")
        if sp is not None:
            a_h.plot(t[sel], np.rad2deg(sp[sel, 2]), lw=1.0, color="k", ls="--", label="heading setpoint")
        a_h.set_ylabel("heading psi [deg]")
        for j, th in enumerate(voy.vessel.thrusters):
            a_t.plot(t[sel], voy.thrust[sel, j] / 1e3, lw=0.9, label=th.name)
        a_t.set_ylabel("commanded thrust [kN]")
        for ax in axes[row]:
            _shade_episodes(ax, analysis, voy.duration_s)
            ax.set_xlim(lo, hi)
            ax.grid(alpha=0.3)
            ax.set_xlabel("time since start of log [s]")
        a_r.set_title(title, fontsize=9, loc="left")
        if row == 0:
            for ax in axes[row]:
                ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    return png_bytes(fig)


def mode_residual_figure(analysis: Analysis, k: int) -> bytes:
    """Residual of each single-thruster failure mode in episode k, mean over its isolation windows (Fig. 6)."""
    plt = pyplot()
    e = analysis.episodes[k]
    iso = e.isolation
    names, groups = analysis.voyage.vessel.names, analysis.voyage.vessel.groups
    colour = _group_colours(groups)
    fig, ax = plt.subplots(figsize=(8, 3.8))
    styles = ["-", "--", "-.", ":"]
    seen: dict[str, int] = {}
    for i, name in enumerate(names):
        j = seen.get(groups[i], 0)
        seen[groups[i]] = j + 1
        eff = iso.effectiveness[i]
        label = name if not np.isfinite(eff) else f"{name} at {eff:.0%}"
        ax.plot(iso.t_offsets_s, iso.mode_residuals[i], color=colour[groups[i]], ls=styles[j % 4], lw=1.3,
                label=label)
    ax.set_xlabel("time into the window [s]" if np.isfinite(iso.effectiveness).any() else "time since detection [s]")
    ax.set_ylabel("residual r [m]")
    ax.set_title(f"Episode {k + 1}: residual of each failure mode (lowest explains the motion best)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    return png_bytes(fig)


def probability_figure(analysis: Analysis) -> bytes:
    """Isolation probabilities per episode, thrusters coloured by group (Fig. 7 and 9)."""
    plt = pyplot()
    names, groups = analysis.voyage.vessel.names, analysis.voyage.vessel.groups
    colour = _group_colours(groups)
    n = max(1, len(analysis.episodes))
    fig, axes = plt.subplots(1, n, figsize=(min(4.5 * n, 14), 3.6), squeeze=False)
    for k, e in enumerate(analysis.episodes):
        ax = axes[0, k]
        p = [e.probabilities[nm] for nm in names]
        ax.bar(range(len(names)), p, color=[colour[g] for g in groups])
        ax.set_xticks(range(len(names)), names, rotation=45, ha="right", fontsize=8)
        ax.set_ylim(0, 1)
        ax.set_ylabel("probability [-]")
        who = culprit(e.thruster, e.group, e.probabilities)
        ax.set_title(f"Episode {k + 1} at {e.detected_at_s:.0f} s: {who}", fontsize=9)
        ax.grid(axis="y", alpha=0.3)
    handles = [plt.Rectangle((0, 0), 1, 1, color=c) for c in colour.values()]
    axes[0, -1].legend(handles, list(colour), title="group", fontsize=8)
    return png_bytes(fig)


def wind_fit_figure(analysis: Analysis, true_curve=None) -> bytes:
    """Fitted C_X, C_Y, C_N with 2-sigma bands, the covered angle range shaded, prior dashed (Fig. 4a)."""
    plt = pyplot()
    fit = analysis.fit
    g = np.linspace(-np.pi, np.pi, 361)
    deg = np.rad2deg(g)
    c, sd, prior = fit.curve_(g), fit.coefficient_std(g), fit.curve_.prior(g)
    w = fit.curve_.weight(g)
    fit_used = analysis.model.wind_curve is fit.curve_
    used = analysis.model.wind_curve(g)
    prior_label = "prior: " + ("Blendermann OSV row" if fit.prior_source_ == BLENDERMANN_PRIOR
                               else "vessel's last good fit")
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.4), sharex=True)
    lo, hi = fit.gamma_range_deg_
    for j, (ax, lab) in enumerate(zip(axes, ("C_X", "C_Y", "C_N"), strict=True)):
        band = 2 * np.where(w > 0, sd[:, j], np.nan)
        ax.fill_between(deg, c[:, j] - band, c[:, j] + band, color="tab:blue", alpha=0.2, label="fit +- 2 se")
        ax.plot(deg, c[:, j], color="tab:blue", label="fit" if not fit_used else "fit, used by the model")
        if not fit_used:
            ax.plot(deg, used[:, j], color="tab:red", lw=1.0, label="used by the model (fit not trusted)")
        ax.plot(deg, prior[:, j], color="gray", ls="--", label=prior_label)
        if true_curve is not None:
            ax.plot(deg, true_curve(g)[:, j], color="k", ls=":", label="truth")
        ax.axvspan(lo, hi, color="tab:green", alpha=0.15, label="angles the voyage covered")
        ax.set_xlabel("relative wind angle gamma_rw [deg]")
        ax.set_ylabel(f"{lab} [-]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle("Wind coefficients identified from the calibration span (gamma_rw = 0: head wind)")
    fig.tight_layout()
    return png_bytes(fig)


def validation_figure(analysis: Analysis) -> bytes:
    """The fitted model against the measured trajectory on the held-back part of the log: the error at each
    window's end over the whole span, and the first VALIDATION_ZOOM windows drawn in full, each model curve
    re-initialised from the measured state (Fig. 4b)."""
    plt = pyplot()
    val, voy = analysis.validation, analysis.voyage
    t, eta = voy.t_s, voy.eta
    S = val.predicted.shape[1]
    lo, hi = int(val.starts[0]), int(val.starts[-1]) + S
    fig, axes = plt.subplots(4, 1, figsize=(11, 8.4), gridspec_kw={"height_ratios": [1.2, 1, 1, 1]})
    last = np.minimum(val.starts + S - 1, len(t) - 1)
    err = np.hypot(*(val.predicted[:, -1, :2] - eta[last, :2]).T)
    err_psi = np.rad2deg(np.abs(np.angle(np.exp(1j * (val.predicted[:, -1, 2] - eta[last, 2])))))
    a0 = axes[0]
    a0.plot(t[last], err, ".", ms=3, color="tab:blue", label="position error at window end [m]")
    a0.plot(t[last], err_psi, ".", ms=3, color="tab:orange", label="heading error at window end [deg]")
    a0.set_ylabel("error [m] / [deg]")
    a0.set_xlabel("time since start of log [s]")
    a0.set_title(f"Model validation on the held-back span {t[lo]:.0f} to {t[hi - 1]:.0f} s: error at window end "
                 f"RMS {val.position_rms_m:.2f} m, {val.heading_rms_deg:.2f} deg ({val.windows} windows)", fontsize=10)
    a0.grid(alpha=0.3)
    a0.legend(fontsize=8)
    k = min(len(val.starts), VALIDATION_ZOOM)
    z_hi = min(len(t), int(val.starts[k - 1]) + S)
    ref = eta[lo:z_hi, :2].mean(axis=0)
    idx = np.minimum(val.starts[:k, None] + np.arange(S), len(t) - 1)
    tt = np.concatenate([t[idx], np.full((k, 1), np.nan)], axis=1).ravel()  # one line, a gap between windows
    labels = ("north x - mean [m]", "east y - mean [m]", "heading psi [deg]")
    for j, (ax, lab) in enumerate(zip(axes[1:], labels, strict=True)):
        meas = np.rad2deg(eta[lo:z_hi, 2]) if j == 2 else eta[lo:z_hi, j] - ref[j]
        ax.plot(t[lo:z_hi], meas, color="tab:blue", lw=0.8, label="measured")
        pred = np.rad2deg(np.unwrap(val.predicted[:k, :, 2], axis=1)) if j == 2 else val.predicted[:k, :, j] - ref[j]
        ax.plot(tt, np.concatenate([pred, np.full((k, 1), np.nan)], axis=1).ravel(), color="tab:orange", lw=1.2,
                label="model from the measured state, per window")
        ax.plot(t[val.starts[:k]], pred[:, 0], "o", color="tab:orange", ms=3)
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=8)
    axes[1].set_title(f"The first {k} validation windows in full", fontsize=10)
    axes[-1].set_xlabel("time since start of log [s]")
    fig.tight_layout()
    return png_bytes(fig)


def track_figure(analysis: Analysis, ev: Evidence) -> bytes:
    """Measured track and heading with the DP setpoint where logged, and the healthy model's heading (long logs
thinned to each pixel column's extremes, so every excursion shows)."""
    plt = pyplot()
    voy = analysis.voyage
    eta = voy.eta
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4), gridspec_kw={"width_ratios": [1, 2]})
    keep = extremes(voy.t_s, eta[:, 0], eta[:, 1])
    if len(keep) < len(eta):  # thinned: points, since a line between kept points would draw a path never sailed
        a1.plot(eta[keep, 1], eta[keep, 0], ".", ms=1.5, color="tab:blue",
                label="measured (nearest and farthest point per time step)")
    else:
        a1.plot(eta[:, 1], eta[:, 0], lw=0.6, color="tab:blue", label="measured")
    sp = voy.setpoint
    if sp is not None:
        a1.plot(sp[:, 1], sp[:, 0], "k+", ms=12, mew=2, label="DP setpoint")
    a1.set_xlabel("east y [m]")
    a1.set_ylabel("north x [m]")
    a1.set_aspect("equal", adjustable="datalim")
    a1.set_title("Track")
    a1.grid(alpha=0.3)
    a1.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.16))  # below the axes: over no point
    a2.plot(*minmax(voy.t_s, np.rad2deg(eta[:, 2])), lw=0.6, color="tab:blue", label="measured heading")
    a2.plot(*minmax(ev.t_s, np.rad2deg(ev.predicted[:, 2])), lw=0.8, color="tab:orange", label="model, per window")
    if sp is not None:
        a2.plot(*minmax(voy.t_s, np.rad2deg(sp[:, 2])), lw=1.2, color="k", ls="--", label="heading setpoint")
    _shade_episodes(a2, analysis, voy.duration_s)
    a2.set_xlabel("time since start of log [s]")
    a2.set_ylabel("heading psi [deg]")
    a2.set_title("Heading")
    a2.grid(alpha=0.3)
    a2.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3)
    return png_bytes(fig)


SAME_COMMAND_SHARE = 0.005  # commands within this share of the largest one everywhere are drawn as one line


def command_lines(thrust: np.ndarray, names, groups, named: set,
                  found_groups: set) -> list[tuple[list[int], str, bool]]:
    """The lines of the command figure: thrusters with the same command over the whole log (a pair the allocation
    drives alike) as one line, so none hides under another; each with its label and whether an episode was about
    it: the thruster named, or its group found with the thruster undecided."""
    finite = np.isfinite(thrust)
    scale = SAME_COMMAND_SHARE * max(float(np.abs(thrust[finite]).max()) if finite.any() else 0.0, 1e-9)

    def alike(i: int, j: int) -> bool:
        both = finite[:, i] & finite[:, j]
        return bool(both.any() and np.all(np.abs(thrust[both, i] - thrust[both, j]) <= scale))

    lines: list[list[int]] = []
    for j in range(thrust.shape[1]):
        same = next((ln for ln in lines if alike(j, ln[0])), None)
        if same is None:
            lines.append([j])
        else:
            same.append(j)
    out = []
    for ln in lines:
        label = " = ".join(names[j] for j in ln) + (" (one command)" if len(ln) > 1 else "")
        hit = [names[j] for j in ln if names[j] in named]
        undecided = sorted({groups[j] for j in ln if groups[j] in found_groups})
        if hit:
            label += ", named in an episode" if len(ln) == 1 else f", {' and '.join(hit)} named in an episode"
        elif undecided:
            label += f", {'/'.join(undecided)} group found, thruster undecided"
        out.append((ln, label, bool(hit or undecided)))
    return out


def thrust_figure(analysis: Analysis) -> bytes:
    """Commanded thrust of every thruster (min/max per pixel column on long logs), one line for thrusters with the
    same command, drawn thick where an episode named the thruster or found its group."""
    plt = pyplot()
    voy = analysis.voyage
    vessel = voy.vessel
    named = {e.thruster for e in analysis.episodes if e.thruster}
    found_groups = {e.group for e in analysis.episodes if not e.thruster and e.group}
    fig, ax = plt.subplots(figsize=(11, 3.8))
    t, kn = minmax(voy.t_s, voy.thrust / 1e3)
    for cols, label, hot in command_lines(voy.thrust, vessel.names, vessel.groups, named, found_groups):
        ax.plot(t, kn[:, cols[0]], lw=1.6 if hot else 0.6, alpha=1.0 if hot else 0.6, label=label)
    _shade_episodes(ax, analysis, voy.duration_s)
    ax.set_xlabel("time since start of log [s]")
    ax.set_ylabel("commanded thrust [kN]")
    ax.set_title("Thruster commands")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    return png_bytes(fig)


def health_figure(analysis: Analysis) -> bytes:
    """Each thruster's effectiveness over the log (mean with its standard error, the band of losses detection
    could have missed) beside the load it carried, and its expected effectiveness through the log."""
    plt = pyplot()
    h, vessel = analysis.health, analysis.voyage.vessel
    colour = _group_colours(vessel.groups)
    cols = [colour[g] for g in vessel.groups]
    N = len(h.names)
    fig, (ax, axt) = plt.subplots(1, 2, figsize=(12, 0.45 * N + 2.2), gridspec_kw={"width_ratios": [1, 1.6]})
    y = np.arange(N)[::-1]
    ax.barh(y, 1.0 - h.detectable_loss, left=h.detectable_loss, height=0.7, color="0.9",
            label="loss detection could miss")
    ax.errorbar(h.effectiveness, y, xerr=h.stderr, fmt="o", color="k", ms=4, capsize=3, lw=1,
                label="mean over the log, 1 standard error")
    ax.scatter(h.effectiveness, y, c=cols, s=30, zorder=3)
    for yi, ld in zip(y, h.load, strict=True):
        ax.text(1.72, yi, f"{ld:.0%}", va="center", ha="right", fontsize=8)
    ax.text(1.72, N - 0.4, "load", ha="right", fontsize=8, weight="bold")
    ax.axvline(1.55, color="0.8", lw=0.8)
    ax.set_yticks(y, h.names, fontsize=8)
    ax.set_xlim(-0.05, 1.75)
    ax.set_xticks([0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5])
    ax.set_xlabel("share of command delivered [-] (relative to the calibration)")
    ax.set_title("Thruster health over the log", fontsize=10)
    ax.grid(axis="x", alpha=0.3)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2)
    lines = through_log_lines(h.timeline, h.names, vessel.groups, analysis.episodes, analysis.voyage.t_s)
    t, e = minmax(analysis.voyage.t_s, np.stack([v for v, _, _ in lines], axis=1))
    for k, (_v, label, j) in enumerate(lines):
        axt.plot(t, e[:, k], color=cols[j], lw=1.2, ls="-" if k % 2 == 0 else "--", label=label)
    _shade_episodes(axt, analysis, analysis.voyage.duration_s)
    axt.set_ylim(-0.05, 1.1)
    axt.set_xlabel("time since start of log [s]")
    axt.set_ylabel("expected share of command delivered [-]")
    axt.set_title("Through the log (episodes shaded)", fontsize=10)
    axt.grid(alpha=0.3)
    axt.legend(fontsize=7, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.2))  # below: lines run at 0 and 1
    return png_bytes(fig)


def through_log_lines(timeline: np.ndarray, names, groups, episodes,
                      t: np.ndarray) -> list[tuple[np.ndarray, str, int]]:
    """The health figure's lines through the log: (share of command delivered (n,), label, the thruster whose
    colour it takes). Each thruster's expected share, except the thrusters of a group that an episode found with
    the thruster undecided: one line for the group, at the failed one's share (the episode's effectiveness) while
    undecided and its lowest thruster's elsewhere. The expectation under the pair's probabilities would draw each
    of a pair at half its command during a total loss of one of them, which no thruster did."""
    undecided = {e.group for e in episodes if e.thruster is None and e.group}
    lines, done = [], set()
    for j, nm in enumerate(names):
        g = groups[j]
        if g not in undecided:
            lines.append((timeline[:, j], nm, j))
            continue
        if g in done:
            continue
        done.add(g)
        members = [i for i, gi in enumerate(groups) if gi == g]
        v = timeline[:, members].min(axis=1)
        for e in episodes:
            if e.thruster is None and e.group == g:
                lo, hi = episode_samples(t, e)
                v[lo:hi] = 0.0 if e.effectiveness is None else e.effectiveness
        who = " or ".join(names[i] for i in members)
        lines.append((v, f"{who} (the failed one; undecided which)", j))
    return lines


CAPABILITY_MAX_MPS = 50.0  # the plot's outer ring: a curve beyond it is drawn on it


def capability_curves(polar: dict[str, np.ndarray]) -> list[tuple[str, np.ndarray]]:
    """The capability plot's curves: cases whose curves are the same (an episode's failure that is the worst single
    one) drawn once, their labels joined with " = ", so that no line hides under another."""
    out: list[tuple[str, np.ndarray]] = []
    for label, speeds in polar.items():
        same = next((i for i, (_, v) in enumerate(out) if np.array_equal(v, speeds)), None)
        if same is None:
            out.append((label, speeds))
        else:
            out[same] = (f"{out[same][0]} = {label}", out[same][1])
    return out


def capability_figure(analysis: Analysis) -> bytes:
    """The DP capability plot (the highest wind speed held for each relative wind direction, at the voyage's current
    and drift, one curve per case) beside the reserve through the log, intact and with the worst single failure."""
    plt = pyplot()
    r = analysis.reserve
    fig = plt.figure(figsize=(13, 5.4))
    ax = fig.add_subplot(1, 2, 1, projection="polar")
    theta = np.deg2rad(np.append(r.polar_deg, r.polar_deg[0]))
    styles = ("-", "--", "-.", ":")
    top = min(CAPABILITY_MAX_MPS, max(5.0, 1.1 * max(float(v.max()) for v in r.polar.values())))
    for k, (label, speeds) in enumerate(capability_curves(r.polar)):
        ax.plot(theta, np.minimum(np.append(speeds, speeds[0]), top), ls=styles[k % len(styles)], lw=1.6,
                label=f"{label} (lowest {speeds.min():.0f} m/s)")
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)  # clockwise: 90 deg = wind from starboard
    ax.set_ylim(0, top)
    ax.set_rlabel_position(135)
    ax.set_title("Capability: highest wind speed held [m/s]\nby where the wind comes from (0 deg = head wind, "
                 "90 deg = from starboard)", fontsize=9)
    drift = r.drift_n / 1e3
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.08), ncol=1,
              title=f"with the voyage's current and drift: X {drift[0]:.0f} kN, Y {drift[1]:.0f} kN, "
                    f"N {drift[2]:.0f} kN m", title_fontsize=7)
    axt = fig.add_subplot(1, 2, 2)
    t = analysis.voyage.t_s
    tt, vals = minmax(t, np.column_stack([r.intact, r.worst]))
    axt.plot(tt, vals[:, 0], color="tab:blue", lw=1.2, label="intact")
    axt.plot(tt, vals[:, 1], color="tab:orange", lw=1.2, label="worst single thruster lost")
    axt.axhline(1.0, color="tab:red", lw=1.0, ls=":", label="1 = just enough")
    _shade_episodes(axt, analysis, analysis.voyage.duration_s)
    axt.set_ylim(0, None)
    axt.set_xlabel("time since start of log [s]")
    axt.set_ylabel("reserve: multiple of the load the thrusters could counter [-]")
    axt.set_title("Station-keeping reserve through the log (not estimated in episodes and gaps; at most 10)",
                  fontsize=9)
    axt.grid(alpha=0.3)
    axt.legend(fontsize=7, loc="upper right")
    return png_bytes(fig)


REPLAY_TRACK_MIN_M = 5.0  # the replay's track panel shows at least this far each way from the position at onset


def replay_track_half_width(offsets: np.ndarray) -> float:
    """Half the side of the replay's track panel (m): the measured track's farthest point from the onset with a
    margin, at least REPLAY_TRACK_MIN_M; a replay that drifts further leaves the panel (its legend says how far),
    where a panel scaled to it would shrink the measured track to a dot."""
    far = float(np.nanmax(np.abs(offsets))) if np.isfinite(offsets).any() else 0.0
    return max(REPLAY_TRACK_MIN_M, 1.3 * far)


def replay_figure(rep) -> bytes:
    """Counterfactual replay of one episode: track (m from the position at the onset), heading (deg) and residual
    (m) over time, measured against the healthy vessel and each candidate failure run from the onset."""
    plt = pyplot()
    fig, (ax, axh, axr) = plt.subplots(1, 3, figsize=(14, 4.4), gridspec_kw={"width_ratios": [1.1, 1, 1]})
    t = rep.t_s - rep.t_s[0]
    x0, y0 = rep.measured[0, 0], rep.measured[0, 1]
    half = replay_track_half_width(rep.measured[:, :2] - rep.measured[0, :2])
    ax.plot(rep.measured[:, 1] - y0, rep.measured[:, 0] - x0, color="k", lw=2.2, label="measured")
    axh.plot(t, np.rad2deg(np.unwrap(rep.measured[:, 2])), color="k", lw=2.2, label="measured")
    styles = ("--", "-", "-.", ":")
    for m, label in enumerate(rep.labels):
        p = rep.probability[m]
        tag = f"{label}: residual {rep.residual_index[m]:.2f} m" + ("" if np.isnan(p) else f", p = {p:.2f}")
        off = float(np.max(np.abs(rep.predicted[m, :, :2] - rep.measured[0, :2])))
        if off > half:
            tag += f" (leaves the plot: {off:.0f} m off)"
        ls = styles[m % len(styles)]
        ax.plot(rep.predicted[m, :, 1] - y0, rep.predicted[m, :, 0] - x0, ls=ls, lw=1.3, label=tag)
        axh.plot(t, np.rad2deg(np.unwrap(rep.predicted[m, :, 2])), ls=ls, lw=1.3)
        axr.plot(t, rep.residual[m], ls=ls, lw=1.3, label=label)
    ax.plot([0], [0], "ko", ms=5)
    ax.set_xlim(-half, half)
    ax.set_ylim(-half, half)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("east of the position at onset [m]")
    ax.set_ylabel("north of the position at onset [m]")
    ax.set_title(f"Episode {rep.episode}: track from the onset at {rep.t_s[0]:.0f} s", fontsize=10)
    axh.set_xlabel("time since onset [s]")
    axh.set_ylabel("heading [deg]")
    axh.set_title("Heading", fontsize=10)
    axr.set_xlabel("time since onset [s]")
    axr.set_ylabel("residual against the measurement [m]")
    axr.set_title("How far each replay is from what happened", fontsize=10)
    for a in (ax, axh, axr):
        a.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=1)
    return png_bytes(fig)


def all_figures(analysis: Analysis, ev: Evidence, wanted=None, replays=None) -> dict[str, bytes]:
    """The figures of the report by file suffix: those of `wanted` (processing.FIGURES names; None: every one)
    that this analysis has something to draw in; `replays` (replay.Replay per episode) computed if not given."""
    def want(name: str) -> bool:
        return wanted is None or name in wanted

    figs = {}
    for name, draw in (("residual", lambda: residual_figure(analysis, ev)),
                       ("zooms", lambda: zoom_figure(analysis, ev)), ("track", lambda: track_figure(analysis, ev)),
                       ("thrust", lambda: thrust_figure(analysis))):
        if want(name):
            figs[name] = draw()
    if want("health") and analysis.health is not None:
        figs["health"] = health_figure(analysis)
    if want("capability") and analysis.reserve is not None:
        figs["capability"] = capability_figure(analysis)
    if want("windfit") and analysis.fit is not None:
        figs["windfit"] = wind_fit_figure(analysis)
    if want("validation") and analysis.validation is not None:
        figs["validation"] = validation_figure(analysis)
    if analysis.episodes:
        if want("probabilities"):
            figs["probabilities"] = probability_figure(analysis)
        for k in range(len(analysis.episodes)):
            if want("modes"):
                figs[f"modes{k + 1}"] = mode_residual_figure(analysis, k)
        if want("replay"):
            if replays is None:
                from ..fdi.replay import replays as replay_all

                replays = replay_all(analysis)
            for rep in replays:
                figs[f"replay{rep.episode}"] = replay_figure(rep)
    return figs
