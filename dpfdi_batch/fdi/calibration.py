"""Calibration of one voyage, the step before detection: the wind fit and its validation on held-back data, the
model and its inputs, the equation error the bias learns from, and the threshold with the window grid it was set on.

Pure: takes a Voyage and a MethodConfig, returns a Calibration; `inspect` and `fit-wind` stop here, `analyze_voyage`
goes on to detection and isolation.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import AnalysisError
from ..ingest.voyage import Voyage
from ..model.dynamics import Model, relative_wind, wrap
from ..model.signals import smooth
from ..model.wavedrift import envelope_regressors, fit_wave_drift
from ..model.windcoef import NoWind
from ..model.windfit import WindFit, WindPrior, fit_wind
from ..model.windows import Drive, Mapped, predict, valid_starts
from .detection import (
    Threshold,
    calibrate,
    equation_error,
    equation_interior,
    make_drive,
    trailing_bias,
    window_residuals,
)
from .glr import LossEvidence, loss_evidence, loss_limit
from .methods import MethodConfig

CALIBRATION_ENVELOPE_STEP_S = 5.0
WHOLE_LOG_ENVELOPE_STEP_S = 10.0  # a whole log has more windows than a leading span: a coarser grid does
TRIM_ITERATIONS = 8
MIN_CALIBRATION_WINDOWS = 30
EXTRAPOLATED_SHARE = 0.1  # a narrow wind fit is a warning when this share of the log lies outside its angles
MIN_USABLE_SHARE = 0.3  # a whole-log calibration needs this share of the log usable (outside earlier episodes)


@dataclass(frozen=True)
class Validation:
    """Model vs measurement on the held-back part of the calibration span, at the end of each window."""

    windows: int
    position_rms_m: float
    position_max_m: float
    heading_rms_deg: float
    heading_max_deg: float
    starts: np.ndarray = field(repr=False)  # (B,) sample index of each validation window's start
    predicted: np.ndarray = field(repr=False)  # (B, S, 3) the model's eta over each window

    def scores(self) -> dict:
        """The numbers, for JSON."""
        return {"windows": self.windows, "position_rms_m": self.position_rms_m, "position_max_m": self.position_max_m,
                "heading_rms_deg": self.heading_rms_deg, "heading_max_deg": self.heading_max_deg}


def _validate(model, drive, valid, lo, hi, S, bias_fn) -> Validation | None:
    starts = valid_starts(valid, S, S - 1, lo, hi - S + 1)
    if not len(starts):
        return None
    n_thr = drive.thrust.shape[1]
    traj = predict(model, drive, starts, S, np.ones((1, n_thr)), bias_fn(starts))[:, 0, :, :3]
    pred, meas = traj[:, -1], drive.meas[starts + S - 1]
    pos = np.hypot(pred[:, 0] - meas[:, 0], pred[:, 1] - meas[:, 1])
    hdg = np.rad2deg(np.abs(wrap(pred[:, 2] - meas[:, 2])))
    return Validation(len(starts), float(np.sqrt(np.mean(pos**2))), float(pos.max()),
                      float(np.sqrt(np.mean(hdg**2))), float(hdg.max()), starts, traj)


@dataclass(frozen=True)
class Calibration:
    """What detection needs from the fault-free part of a voyage: the wind fit and its validation, the model and its
    inputs, the equation error the bias learns from, the threshold and the fault-free misfit per window."""

    fit: WindFit | None
    curve_source: str
    model: Model
    drive: Drive
    err: np.ndarray | None  # (n, 3) body force the healthy model cannot explain; None without a bias
    validation: Validation | None
    threshold: Threshold
    misfit0: float
    end_s: float  # the calibration span ends here (the whole log: its last sample)
    windows: int  # windows the threshold was set on
    trimmed: int  # windows left out of it because they exceeded it (a failure inside the span)
    excluded_s: float  # time left out of the wind fit and threshold: earlier passes' episodes
    loss: LossEvidence | None = None  # the sequential test's statistic per sample (glr_ratio > 0)
    loss_limit: float = np.inf  # ...and the statistic that raises an alarm, set outside the excluded samples
    slow_loss: LossEvidence | None = None  # the second, low-passed sequential test (slow_glr_ratio > 0)
    slow_loss_limit: float = np.inf
    unvalidated: str = ""  # why the model was not validated (validation None), in words; "" when it was

    def sequential_tests(self, config: MethodConfig) -> list[tuple[str, LossEvidence, float, MethodConfig]]:
        """Each sequential test that runs: its name ("sequential test", "slow sequential test"), evidence, limit
        and the configuration it ran with."""
        tests = [("sequential test", self.loss, self.loss_limit, config),
                 ("slow sequential test", self.slow_loss, self.slow_loss_limit, slow_test(config))]
        return [t for t in tests if t[1] is not None]


def calibrate_voyage(voyage: Voyage, config: MethodConfig, wind_curve=None, wind_prior: WindPrior | None = None,
                     excluded: np.ndarray | None = None) -> Calibration:
    """Wind fit, validation and threshold. `leading` (paper): on the first `calibration_s`, taken as fault-free.
    `whole`: on the whole log less `excluded` (samples of episodes an earlier pass found), the threshold the
    fixed point of the envelope over the windows that do not exceed it, so a failure anywhere cannot set it."""
    vessel, dt = voyage.vessel, voyage.dt
    n = voyage.frame.height
    S = int(round(config.window_s / dt)) + 1
    excluded = np.zeros(n, dtype=bool) if excluded is None else excluded
    whole = config.calibration == "whole"
    cal_end = n if whole else min(n, int(round(config.calibration_s / dt)))
    fit_end = int(round(cal_end * config.fit_fraction))
    valid = voyage.valid
    usable = valid & ~excluded
    t, eta, nu, thrust, wind = voyage.t_s, voyage.eta, voyage.nu, voyage.thrust, voyage.wind_ne
    columns = voyage.thrust_columns  # per-sample configuration where azimuth angles were logged, else None
    if whole and (n < 3 * S or valid.mean() < MIN_USABLE_SHARE):
        raise AnalysisError(f"{voyage.path}: needs at least {3 * config.window_s:.0f} s of log, at least "
                            f"{MIN_USABLE_SHARE:.0%} of it usable; the log has {voyage.duration_s:.0f} s "
                            f"({valid.mean():.0%} usable)")
    if not whole and (n < cal_end + 2 * S or valid[:cal_end].mean() < 0.5):
        raise AnalysisError(f"{voyage.path}: needs a calibration span of {config.calibration_s:.0f} s that is "
                            f"mostly usable plus at least two windows of {config.window_s:.0f} s after it; the log "
                            f"has {voyage.duration_s:.0f} s ({valid[:cal_end].mean():.0%} of the span usable)")
    fit = None
    curve_source = "given by the caller"
    if wind_curve is None and config.wind_model == "fitted":
        sl = slice(0, fit_end)
        fit = fit_wind(vessel, t[sl], eta[sl], nu[sl], np.nan_to_num(thrust[sl]), np.nan_to_num(wind[sl]),
                       usable[sl], config.wind, wind_prior, None if columns is None else np.nan_to_num(columns[sl]))
        wind_curve, curve_source = fit.curve_, "the voyage's fit (its prior outside the covered angles)"
        if fit.flags_ and config.untrusted_fit == "prior":
            wind_curve = fit.curve_.prior
            curve_source = f"the fit's prior ({fit.prior_source_}), the fit not being trusted"
    elif wind_curve is None and config.wind_model == "none":
        wind_curve, curve_source = NoWind(), "none (no wind model)"
    elif wind_curve is None:
        raise AnalysisError(f"wind model {config.wind_model!r} needs the caller to pass its curves")
    model = Model.of(vessel, wind_curve)
    drive = make_drive(t, eta, nu, thrust, wind, vessel.T, dt, config.init, columns)
    L = vessel.length_pp_m
    memory, least = bias_samples(config, dt)
    if config.wave_drift:
        drive = with_wave_drift(model, drive, voyage.nu, usable, fit_end, cal_end, config)
    err = equation_error(model, drive) if config.bias or config.glr_ratio > 0 else None

    def bias_for(starts):
        return trailing_bias(err, usable, starts, memory, least) if config.bias else None

    validation = _validate(model, drive, usable, fit_end, cal_end, S, bias_for)
    unvalidated = "" if validation is not None else _unvalidated(t, dt, valid, excluded, fit_end, cal_end, config)
    if config.threshold == "mu_k_sigma":
        cal_step = S - 1
    else:
        cal_step = max(1, int(round((WHOLE_LOG_ENVELOPE_STEP_S if whole else CALIBRATION_ENVELOPE_STEP_S) / dt)))
    # Calibration windows see the bias as operation does: learnt from the past only, never from themselves; and
    # from a full memory of it, where windows with a shorter past are judged against a wider limit.
    full_past = config.bias and (not whole or config.bias_short_margin > 0)
    cal_lo = min(memory, max(0, cal_end - 2 * S)) if full_past else 0
    cal_starts = valid_starts(usable, S, cal_step, cal_lo, cal_end - S + 1)
    if len(cal_starts) < 3:
        raise AnalysisError(f"{voyage.path}: too few usable windows in the calibration span to set a threshold")
    r_cal = window_residuals(model, drive, cal_starts, S, config, L, bias_for(cal_starts))
    keep = np.ones(len(r_cal), dtype=bool)
    threshold = calibrate(r_cal, config)
    if whole:
        for _ in range(TRIM_ITERATIONS):  # the envelope of the windows that stay under it
            below = threshold.ratio(r_cal).max(axis=1) <= 1.0
            if np.array_equal(below, keep) or below.sum() < MIN_CALIBRATION_WINDOWS:
                break
            keep = below
            threshold = calibrate(r_cal[keep], config)
    misfit0 = float(np.mean((r_cal[keep] ** 2).mean(axis=1)))
    limit_from = usable & (np.arange(n) < cal_end)
    forces = drive.thruster_forces()  # each made when a test asks for it: a long log's (N, n, 3) is never held
    tests = drifting_tests(config, drive)
    loss, limit = sequential_test(err, forces, dt, valid, limit_from, tests)
    slow, slow_limit = sequential_test(err, forces, dt, valid, limit_from, slow_test(tests))
    return Calibration(fit, curve_source, model, drive, err, validation, threshold, misfit0, float(t[cal_end - 1]),
                       int(keep.sum()), int((~keep).sum()), float(excluded.sum() * dt), loss, limit, slow, slow_limit,
                       unvalidated)


def with_wave_drift(model: Model, drive: Drive, nu: np.ndarray, usable: np.ndarray, fit_end: int, cal_end: int,
                    config: MethodConfig) -> Drive:
    """The drive with the slow wave drift learnt on the fit span [0, fit_end) and scored on [fit_end, cal_end) of
    the usable samples (model/wavedrift.py), where an axis predicts the held-back part; as it was where none does."""
    X = envelope_regressors(nu, drive.dt)
    i = np.arange(len(usable))
    fit = fit_wave_drift(equation_error(model, drive), X, usable & (i < fit_end),
                         usable & (i >= fit_end) & (i < cal_end), drive.dt, config.wave_drift_min_r2,
                         config.wave_drift_axes)
    return replace(drive, drift=fit.force(X, drive.dt)) if fit.used.any() else drive


def drifting_tests(config: MethodConfig, drive: Drive) -> MethodConfig:
    """The configuration the sequential tests run with: the method's, or its wave_drift_glr_ratios on a log whose
    wave drift model is used (the drive has its force)."""
    if drive.drift is None or not config.wave_drift_glr_ratios:
        return config
    fast, slow = config.wave_drift_glr_ratios
    return replace(config, glr_ratio=fast, slow_glr_ratio=slow)


def _unvalidated(t: np.ndarray, dt: float, valid: np.ndarray, excluded: np.ndarray, fit_end: int, cal_end: int,
                 config: MethodConfig) -> str:
    """Why no validation window fitted in the held-back part of the calibration span, in words."""
    held = slice(fit_end, cal_end)
    in_episodes = float((excluded[held] & valid[held]).sum() * dt)
    in_gaps = float((~valid[held]).sum() * dt)
    return (f"no {config.window_s:.0f} s window of the held-back part of the calibration span "
            f"({t[min(fit_end, len(t) - 1)]:.0f} to {t[cal_end - 1]:.0f} s, its last {1 - config.fit_fraction:.0%}) "
            f"is free of episodes and gaps ({in_episodes:.0f} s of it inside episodes an earlier pass found, "
            f"{in_gaps:.0f} s in gaps): the fitted model was not checked on data it was not fitted to, and its "
            "thresholds rest on the fitted part alone")


def slow_test(config: MethodConfig) -> MethodConfig:
    """The second sequential test's configuration: the first's with the slow test's ratio, memory and low-pass."""
    return replace(config, glr_ratio=config.slow_glr_ratio, glr_memory_s=config.slow_glr_memory_s,
                   glr_smooth_s=config.slow_glr_smooth_s, slow_glr_ratio=0.0)


def sequential_test(err: np.ndarray, forces: Sequence[np.ndarray], dt: float, valid: np.ndarray,
                    limit_from: np.ndarray, config: MethodConfig) -> tuple[LossEvidence | None, float]:
    """The sequential test's evidence of a loss per sample and its limit, set on the samples `limit_from`, from the
    equation error and each thruster's commanded force (`Drive.thruster_forces`); none without glr_ratio. The test
    takes no evidence where the error is held (equation_error) or where its own low-pass (glr_smooth_s)
    extrapolates: an alarm at a log's first or last samples would be a smoothing's edge."""
    if config.glr_ratio <= 0:
        return None, np.inf
    if config.glr_smooth_s > 0:
        err = smooth(err, dt, config.glr_smooth_s)
        forces = Mapped(forces, lambda f: smooth(f, dt, config.glr_smooth_s))
    inside = valid & equation_interior(len(err), dt, config.glr_smooth_s)
    loss = loss_evidence(err, forces, inside, dt, config.glr_memory_s, config.glr_horizon_s, config.glr_grid_s)
    return loss, loss_limit(loss, limit_from, config.glr_ratio)


def bias_samples(config: MethodConfig, dt: float) -> tuple[int, int | None]:
    """The bias's memory and the least past a window learns it from, in samples (None: the memory)."""
    least = int(round(config.bias_least_s / dt)) if config.bias_least_s > 0 else None
    return int(round(config.bias_memory_s / dt)), least


def fit_warnings(fit: WindFit, voyage: Voyage) -> list[str]:
    """The wind fit's flags as warnings where they bear on the result: a span too short always; an angle range too
    narrow when at least EXTRAPOLATED_SHARE of the log lies where the prior outweighs the fit (blend weight < 0.5)."""
    out = []
    for flag in fit.flags_:
        if not flag.startswith("relative wind angle"):
            out.append(f"wind fit: {flag}")
            continue
        share = prior_share(fit, relative_wind_angles(voyage, voyage.valid))
        if share >= EXTRAPOLATED_SHARE:
            lo, hi = fit.gamma_range_deg_
            out.append(f"wind fit: {flag} ({lo:.0f} to {hi:.0f} deg); {share:.0%} of the log lay outside that "
                       "range, where the model runs mostly on the prior")
    return out


def relative_wind_angles(voyage: Voyage, mask: np.ndarray) -> np.ndarray:
    """Relative wind angle (rad) of the samples in `mask` where it is defined."""
    eta, nu, w = voyage.eta[mask], voyage.nu[mask], voyage.wind_ne[mask]
    gamma = relative_wind(eta[:, 2], nu[:, 0], nu[:, 1], w[:, 0], w[:, 1])[1]
    return gamma[np.isfinite(gamma)]


def prior_share(fit: WindFit, gamma: np.ndarray) -> float:
    """Share of the angles `gamma` where the wind fit's prior outweighs its data (blend weight under 0.5)."""
    return float(np.mean(fit.curve_.weight(gamma) < 0.5)) if len(gamma) else 0.0
