"""PNG figures a DP engineer can read: units on every axis, legends, detections marked.

Plotting only: every number comes from an Analysis or Evidence computed elsewhere. matplotlib is imported
lazily (with the Agg backend), so the analysis path never pays for it.
"""

from __future__ import annotations

import io

import numpy as np

from ..analysis import Analysis
from ..evidence import Evidence
from ..windfit import BLENDERMANN_PRIOR

GROUP_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink",
                 "tab:gray", "tab:olive", "tab:cyan")


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    _plt().close(fig)
    return buf.getvalue()


def _group_colours(groups) -> dict[str, str]:
    """One colour per thruster group, in the vessel file's order."""
    return {g: GROUP_COLOURS[i % len(GROUP_COLOURS)] for i, g in enumerate(dict.fromkeys(groups))}


def _shade_episodes(ax, analysis: Analysis, end_s: float) -> None:
    for k, e in enumerate(analysis.episodes):
        ax.axvspan(e.detected_at_s, e.ended_at_s if e.ended_at_s is not None else end_s, color="tab:red",
                   alpha=0.12, label="episode" if k == 0 else None)
        ax.axvline(e.detected_at_s, color="tab:red", lw=1.2, ls="--", label="detection" if k == 0 else None)


def residual_figure(analysis: Analysis, ev: Evidence) -> bytes:
    """Residual of the healthy model in consecutive windows against its limit (paper Fig. 5 and 8)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(11, 3.8))
    ax.plot(ev.t_s, ev.residual, lw=0.8, color="tab:blue", label=f"residual r ({analysis.method.residual})")
    ax.plot(ev.t_s, ev.limit, lw=1.0, color="k", ls=":", label="threshold")
    if analysis.method.calibration == "leading":  # the whole-log calibration has no span to show
        ax.axvspan(0, analysis.calibration_end_s, color="tab:green", alpha=0.08, label="calibration span")
    _shade_episodes(ax, analysis, float(ev.t_s[-1]))
    ax.set_xlabel("time since start of log [s]")
    ax.set_ylabel("residual r [m]")
    ax.set_title(f"Detection: healthy-model residual per {analysis.method.window_s:.0f} s window "
                 f"(method {analysis.method.name})")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=8, ncol=3)
    return _png(fig)


def mode_residual_figure(analysis: Analysis, k: int) -> bytes:
    """Residual of each single-thruster failure mode in episode k, mean over its isolation windows (Fig. 6)."""
    plt = _plt()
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
    return _png(fig)


def probability_figure(analysis: Analysis) -> bytes:
    """Isolation probabilities per episode, thrusters coloured by group (Fig. 7 and 9)."""
    plt = _plt()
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
        who = e.thruster or f"{e.group} group"
        ax.set_title(f"Episode {k + 1} at {e.detected_at_s:.0f} s: {who}", fontsize=9)
        ax.grid(axis="y", alpha=0.3)
    handles = [plt.Rectangle((0, 0), 1, 1, color=c) for c in colour.values()]
    axes[0, -1].legend(handles, list(colour), title="group", fontsize=8)
    return _png(fig)


def wind_fit_figure(analysis: Analysis, true_curve=None) -> bytes:
    """Fitted C_X, C_Y, C_N with 2-sigma bands, the covered angle range shaded, prior dashed (Fig. 4a)."""
    plt = _plt()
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
    return _png(fig)


def validation_figure(analysis: Analysis) -> bytes:
    """The fitted model against the measured trajectory on the held-back part of the calibration span, one curve
    per window re-initialised from the measured state (Fig. 4b)."""
    plt = _plt()
    val, voy = analysis.validation, analysis.voyage
    t, eta = voy.t_s, voy.eta
    lo, hi = int(val.starts[0]), int(val.starts[-1]) + val.predicted.shape[1]
    ref = eta[lo:hi, :2].mean(axis=0)
    fig, axes = plt.subplots(3, 1, figsize=(11, 6.5), sharex=True)
    labels = ("north x - mean [m]", "east y - mean [m]", "heading psi [deg]")
    for j, (ax, lab) in enumerate(zip(axes, labels, strict=True)):
        meas = np.rad2deg(eta[lo:hi, 2]) if j == 2 else eta[lo:hi, j] - ref[j]
        ax.plot(t[lo:hi], meas, color="tab:blue", lw=0.8, label="measured")
        for b, st in enumerate(val.starts):
            tt = t[st: st + val.predicted.shape[1]]
            pred = np.rad2deg(np.unwrap(val.predicted[b, :, 2])) if j == 2 else val.predicted[b, :, j] - ref[j]
            ax.plot(tt[: len(pred)], pred[: len(tt)], color="tab:orange", lw=1.2,
                    label="model from the measured state, per window" if b == 0 else None)
            ax.plot(tt[0], pred[0], "o", color="tab:orange", ms=3)
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("time since start of log [s]")
    fig.suptitle(f"Model validation on the held-back span {t[lo]:.0f} to {t[hi - 1]:.0f} s: error at window end "
                 f"RMS {val.position_rms_m:.2f} m, {val.heading_rms_deg:.2f} deg ({val.windows} windows)")
    fig.tight_layout()
    return _png(fig)


def track_figure(analysis: Analysis, ev: Evidence) -> bytes:
    """Measured track and heading with the DP setpoint where logged, and the healthy model's heading."""
    plt = _plt()
    voy = analysis.voyage
    eta = voy.eta
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4), gridspec_kw={"width_ratios": [1, 2]})
    a1.plot(eta[:, 1], eta[:, 0], lw=0.6, color="tab:blue", label="measured")
    sp = voy.setpoint
    if sp is not None:
        a1.plot(sp[:, 1], sp[:, 0], "k+", ms=12, mew=2, label="DP setpoint")
    a1.set_xlabel("east y [m]")
    a1.set_ylabel("north x [m]")
    a1.set_aspect("equal", adjustable="datalim")
    a1.set_title("Track")
    a1.grid(alpha=0.3)
    a1.legend(fontsize=8)
    a2.plot(voy.t_s, np.rad2deg(eta[:, 2]), lw=0.6, color="tab:blue", label="measured heading")
    a2.plot(ev.t_s, np.rad2deg(ev.predicted[:, 2]), lw=0.8, color="tab:orange", label="model, per window")
    if sp is not None:
        a2.plot(voy.t_s, np.rad2deg(sp[:, 2]), lw=1.2, color="k", ls="--", label="heading setpoint")
    _shade_episodes(a2, analysis, voy.duration_s)
    a2.set_xlabel("time since start of log [s]")
    a2.set_ylabel("heading psi [deg]")
    a2.set_title("Heading")
    a2.grid(alpha=0.3)
    a2.legend(fontsize=8)
    return _png(fig)


def thrust_figure(analysis: Analysis) -> bytes:
    """Commanded thrust of every thruster, the isolated ones drawn thick."""
    plt = _plt()
    voy = analysis.voyage
    named = {e.thruster for e in analysis.episodes if e.thruster}
    groups = {e.group for e in analysis.episodes if not e.thruster}
    fig, ax = plt.subplots(figsize=(11, 3.8))
    for j, th in enumerate(voy.vessel.thrusters):
        hot = th.name in named or (th.group or th.name) in groups
        ax.plot(voy.t_s, voy.thrust[:, j] / 1e3, lw=1.6 if hot else 0.6, alpha=1.0 if hot else 0.6,
                label=th.name + (" (isolated)" if hot else ""))
    _shade_episodes(ax, analysis, voy.duration_s)
    ax.set_xlabel("time since start of log [s]")
    ax.set_ylabel("commanded thrust [kN]")
    ax.set_title("Thruster commands")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=4)
    return _png(fig)


def all_figures(analysis: Analysis, ev: Evidence) -> dict[str, bytes]:
    """Every figure of the report by file suffix."""
    figs = {"residual": residual_figure(analysis, ev), "track": track_figure(analysis, ev),
            "thrust": thrust_figure(analysis)}
    if analysis.fit is not None:
        figs["windfit"] = wind_fit_figure(analysis)
    if analysis.validation is not None:
        figs["validation"] = validation_figure(analysis)
    if analysis.episodes:
        figs["probabilities"] = probability_figure(analysis)
        for k in range(len(analysis.episodes)):
            figs[f"modes{k + 1}"] = mode_residual_figure(analysis, k)
    return figs
