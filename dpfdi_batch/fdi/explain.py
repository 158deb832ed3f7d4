"""What else could explain an episode: the plain statements an investigator needs before trusting its verdict.

Each check is measured on the episode itself: a close pair the evidence cannot split, a thruster that carried
little, saturated thrusters, wind angles the fit did not cover, gaps, a change of wind at the onset, and whether a
wind-load error or a change of current (a steady extra force) would explain the excursion as well as the failure.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..model.dynamics import wrap
from .analysis import isolation_windows
from .calibration import prior_share, relative_wind_angles
from .isolation import mode_misfits

LOW_LOAD = 0.05  # a thruster carrying less than this share of its rating has little to lose
SATURATED = 0.98  # share of the rating at which a command counts as saturated
SATURATED_SHARE = 0.1  # ...for at least this share of the episode's first minutes
LOOK_S = 300.0  # the part of the episode looked at
WIND_CHANGE_MPS, WIND_CHANGE_DEG = 2.0, 20.0  # a change of mean wind at the onset worth saying
WIND_LOAD_ERROR = 0.25  # wind-load error tried as an explanation (the fit's coefficients are rarely better)
AS_WELL = 1.0  # an alternative explains "as well" when its misfit is at most this multiple of the failure's
ALIKE = 0.98  # two thrusters push alike when their force columns (yaw over Lpp) are this close in cosine


CLOSE = 0.1  # of the length between perpendiculars: thrusters this near each other "sit close together"


def _placed(vessel, idx: list[int]) -> str:
    """How thrusters that push alike sit: close together, or that far apart (along one line of force)."""
    xy = np.array([[vessel.thrusters[i].x_m, vessel.thrusters[i].y_m] for i in idx])
    span = float(np.max(np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))))
    if span <= CLOSE * vessel.length_pp_m:
        return "sit close together and push the same way"
    return f"sit up to {span:.0f} m apart but pushed along the same line"


def caveats(analysis, k: int) -> list[str]:
    """Statements for episode k (0-based); empty when nothing else could explain it."""
    ep = analysis.episodes[k]
    voyage, iso = analysis.voyage, ep.isolation
    vessel, t = voyage.vessel, voyage.t_s
    names, groups = vessel.names, vessel.groups
    onset = ep.onset_s if ep.onset_s is not None else ep.detected_at_s
    end = min(float(t[-1]) if ep.ended_at_s is None else ep.ended_at_s, onset + LOOK_S)
    during = (t >= onset) & (t <= max(end, ep.detected_at_s))
    before = (t >= onset - LOOK_S) & (t < onset)
    p = iso.probabilities
    best = int(np.argmax(p))
    out = []
    rivals = [i for i in range(len(names)) if i != best and p[i] >= 0.2]

    def who_and_odds(others: list[int]) -> tuple[str, str]:
        return (" and ".join(names[i] for i in [best, *others]), " / ".join(f"{p[i]:.2f}" for i in [best, *others]))

    if rivals and p[best] < analysis.method.decide_probability:
        who, odds = who_and_odds(rivals)
        if all(groups[i] == groups[best] for i in rivals):
            out.append(f"{who} {_placed(vessel, [best, *rivals])}: the evidence cannot tell them apart (p = {odds}); "
                       f"together they hold p = {ep.group_probability:.2f} for their group")
        else:  # a turned azimuth beside a tunnel thruster, say: alike now, though the vessel file groups them apart
            named = (f"so the group named ({ep.group}, p = {ep.group_probability:.2f}) is as uncertain as the "
                     "thruster") if ep.group else "so neither a thruster nor a group is named"
            out.append(f"{who} pushed alike during the episode, though in different groups "
                       f"({_placed(vessel, [best, *rivals])}): the evidence cannot tell them apart (p = {odds}), "
                       + named)
    elif rivals:  # named, but a thruster of another group that pushed alike takes a real share
        cos = {i: _alike(voyage, during, best, i) for i in rivals if groups[i] != groups[best]}
        alike = [i for i, c in cos.items() if c >= ALIKE]
        if alike:
            who, odds = who_and_odds(alike)
            out.append(f"{who} pushed alike during the episode, though in different groups (their force and "
                       f"moment per newton agree to a cosine of {min(cos[i] for i in alike):.3f}): the evidence "
                       f"leans to {names[best]} without settling it (p = {odds}), and the group named "
                       f"({groups[best]}) is as uncertain as the thruster")
    rating = vessel.max_thrust_n
    cmd = np.abs(voyage.thrust)
    ref = before if before.any() else during
    load = np.nanmean(cmd[ref, best]) / rating[best] if ref.any() else np.nan
    if np.isfinite(load) and load < LOW_LOAD:
        out.append(f"{names[best]} carried only {load:.0%} of its rating before the episode: losing it moves the "
                   "vessel little, so the isolation rests on weak evidence")
    if during.any():
        sat = np.mean(cmd[during] >= SATURATED * rating, axis=0)
        hot = [names[i] for i in np.flatnonzero(sat >= SATURATED_SHARE)]
        if hot:
            out.append(f"{', '.join(hot)} ran at {SATURATED:.0%} of their rating or more for part of the episode: "
                       "the DP could not make up for the loss, and a saturated thruster's share cannot be told")
        gaps = float(np.sum(~voyage.valid[during]) * voyage.dt)
        if gaps > 0:
            out.append(f"{gaps:.0f} s of the episode's first minutes were unusable (gaps or bad values)")
    out += _wind_coverage(analysis, during)
    out += _wind_change(voyage, before, during)
    out += _alternatives(analysis, ep)
    return out


def _alike(voyage, during: np.ndarray, i: int, j: int) -> float:
    """Mean cosine between thrusters i's and j's force columns over `during` (the logged azimuth angles where there
    are some), the yaw row over Lpp so that a metre of lever arm counts as a share of the hull."""
    cols = voyage.thrust_columns
    cols = voyage.vessel.T[None] if cols is None or not during.any() else cols[during]
    scale = np.array([1.0, 1.0, 1.0 / voyage.vessel.length_pp_m])[None, :]
    a, b = cols[:, :, i] * scale, cols[:, :, j] * scale
    cos = np.sum(a * b, axis=1) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
    return float(np.mean(cos))


def _wind_coverage(analysis, during: np.ndarray) -> list[str]:
    fit = analysis.fit
    if fit is None or not during.any():
        return []
    gamma = relative_wind_angles(analysis.voyage, during)
    if not len(gamma) or prior_share(fit, gamma) < 0.5:
        return []
    lo, hi = fit.gamma_range_deg_
    g = np.rad2deg(gamma)
    return [f"during the episode the relative wind came from {np.min(g):.0f} to {np.max(g):.0f} deg, where the wind "
            f"fit (which covered {lo:.0f} to {hi:.0f} deg) runs on its prior"]


def _wind_change(voyage, before: np.ndarray, during: np.ndarray) -> list[str]:
    if not before.any() or not during.any():
        return []
    f = voyage.frame
    speed, came = f["wind_speed_mps"].to_numpy(), f["wind_from_rad"].to_numpy()
    s0, s1 = np.nanmean(speed[before]), np.nanmean(speed[during])
    d0 = np.angle(np.nanmean(np.exp(1j * came[before])))
    d1 = np.angle(np.nanmean(np.exp(1j * came[during])))
    turn = float(np.rad2deg(abs(wrap(d1 - d0))))
    if abs(s1 - s0) < WIND_CHANGE_MPS and turn < WIND_CHANGE_DEG:
        return []
    return [f"the wind changed at the onset: {s0:.1f} to {s1:.1f} m/s, from {np.rad2deg(d0) % 360:.0f} to "
            f"{np.rad2deg(d1) % 360:.0f} deg (the model is driven by the measured wind, so this matters only as far "
            "as the wind model is wrong: see the next statement)"]


def _alternatives(analysis, ep) -> list[str]:
    """Healthy-model misfit on the episode's first isolation windows (the bias frozen at the onset) with the wind
    load off by +-WIND_LOAD_ERROR, and with a steady extra force (a change of current) fitted to them, against the
    isolated failure's misfit on the same windows."""
    iso, v = ep.isolation, analysis.verdicts
    span = ep.span
    if analysis.method.isolation != "posterior":  # the paper's scores are mean residuals, not misfits
        return []
    idx = isolation_windows(span.first, span.last + 1, analysis.window_samples, analysis.window_step,
                            analysis.method.isolation_windows)
    if not len(idx):
        return []
    starts = v.starts[idx]
    S, L = analysis.window_samples, analysis.voyage.vessel.length_pp_m
    N = len(analysis.voyage.vessel.names)
    healthy = np.ones((1, N)) if iso.base is None else np.asarray(iso.base, dtype=float)[None]
    bias = v.bias[idx] if analysis.method.bias else np.zeros((len(idx), 3))
    # the healthy model's and the isolated failure's misfits on these same windows (the isolation may have taken
    # more of the episode's)
    method = analysis.method
    healthy_misfit, failure = (float(x) for x in mode_misfits(analysis.model, analysis.drive, starts, S,
                                                              np.vstack([healthy, iso.failure()[None]]), bias,
                                                              method, L))
    out = []
    wind_best = np.inf
    for scale in (1.0 - WIND_LOAD_ERROR, 1.0 + WIND_LOAD_ERROR):
        model = replace(analysis.model, wind_scale=analysis.model.wind_scale * scale)
        wind_best = min(wind_best, float(mode_misfits(model, analysis.drive, starts, S, healthy, bias, method, L)[0]))
    if wind_best <= AS_WELL * failure:
        out.append(f"a wind load {WIND_LOAD_ERROR:.0%} off the model's would explain the excursion as well as the "
                   f"failure (misfit {wind_best:.2f} against {failure:.2f} m^2): the wind may be to blame")
    else:
        out.append(f"a wind load {WIND_LOAD_ERROR:.0%} off the model's does not explain it (misfit {wind_best:.2f} "
                   f"against the failure's {failure:.2f} and the healthy model's {healthy_misfit:.2f} m^2)")
    if analysis.calibration is not None and analysis.calibration.err is not None:
        err = analysis.calibration.err
        rows = (starts[:, None] + np.arange(S)).ravel()
        steady = np.nanmean(err[rows], axis=0)  # the one force that best closes the balance over these windows
        current = float(mode_misfits(analysis.model, analysis.drive, starts, S, healthy,
                                     np.broadcast_to(steady, (len(idx), 3)), method, L)[0])
        extra = float(np.hypot(*(steady[:2] - bias.mean(axis=0)[:2])) / 1e3)
        if current <= AS_WELL * failure:
            out.append(f"a change of current (a steady extra force of {extra:.0f} kN from the onset) would "
                       f"explain it as well (misfit {current:.2f} against {failure:.2f} m^2, with three free numbers "
                       "against the failure's one): once the DP has made up for it, a lost thruster at a steady "
                       "command looks like a steady force; its timing with the thruster's command is the evidence")
        else:
            out.append(f"a change of current (a steady extra force of {extra:.0f} kN) does not explain it (misfit "
                       f"{current:.2f} against the failure's {failure:.2f} m^2)")
    return out
