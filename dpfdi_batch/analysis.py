"""One voyage analysed end to end: wind fit, validation, threshold, detection, episodes, isolation.

Pure: takes a Voyage and a MethodConfig, returns an Analysis; no files, no printing, no clock.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .detection import (
    AlarmRule,
    EpisodeSpan,
    Threshold,
    WindowVerdicts,
    calibrate,
    detect_episodes,
    equation_error,
    first_alarm,
    make_drive,
    trailing_bias,
    window_residuals,
)
from .errors import AnalysisError
from .ingest.voyage import Voyage
from .isolation import Isolation, paper_isolation, posterior_isolation
from .methods import MethodConfig
from .model import Model, wrap
from .windcoef import NoWind
from .windfit import WindFit, WindPrior, fit_wind
from .windows import Drive, mode_residuals, predict, valid_starts

CALIBRATION_ENVELOPE_STEP_S = 5.0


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


@dataclass(frozen=True)
class Episode:
    """One detected failure episode; times in s since the log's first message."""

    detected_at_s: float
    ended_at_s: float | None
    thruster: str | None
    group: str | None
    probabilities: dict[str, float]
    group_probability: float
    effectiveness: float | None
    isolation: Isolation
    span: EpisodeSpan


@dataclass(frozen=True)
class Analysis:
    voyage: Voyage
    method: MethodConfig
    fit: WindFit | None
    validation: Validation | None
    threshold: Threshold
    verdicts: WindowVerdicts
    window_samples: int
    window_step: int  # samples between window starts
    episodes: tuple[Episode, ...]
    calibration_end_s: float
    warnings: tuple[str, ...]
    model: Model
    drive: Drive
    wind_curve_source: str = ""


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


def analyze_voyage(voyage: Voyage, config: MethodConfig, wind_curve=None, wind_prior: WindPrior | None = None
                   ) -> Analysis:
    """Run the configured method on a voyage. `wind_curve` overrides the fit (ablations: true curves);
    `wind_prior` replaces the fit's Blendermann prior (the vessel's last good fit)."""
    vessel, dt = voyage.vessel, voyage.dt
    n = voyage.frame.height
    S = int(round(config.window_s / dt)) + 1
    step = max(1, int(round(config.step_s / dt)))
    cal_end = min(n, int(round(config.calibration_s / dt)))
    fit_end = int(round(cal_end * config.fit_fraction))
    valid = voyage.valid
    t, eta, nu, thrust, wind = voyage.t_s, voyage.eta, voyage.nu, voyage.thrust, voyage.wind_ne
    if n < cal_end + 2 * S or valid[:cal_end].mean() < 0.5:
        raise AnalysisError(f"{voyage.path}: needs a calibration span of {config.calibration_s:.0f} s that is "
                            f"mostly usable plus at least two windows of {config.window_s:.0f} s after it; the log "
                            f"has {voyage.duration_s:.0f} s ({valid[:cal_end].mean():.0%} of the span usable)")
    fit = None
    curve_source = "given by the caller"
    if wind_curve is None and config.wind_model == "fitted":
        sl = slice(0, fit_end)
        fit = fit_wind(vessel, t[sl], eta[sl], nu[sl], np.nan_to_num(thrust[sl]), np.nan_to_num(wind[sl]),
                       valid[sl], config.wind, wind_prior)
        wind_curve, curve_source = fit.curve_, "the voyage's fit (its prior outside the covered angles)"
        if fit.flags_ and config.untrusted_fit == "prior":
            wind_curve = fit.curve_.prior
            curve_source = f"the fit's prior ({fit.prior_source_}), the fit not being trusted"
    elif wind_curve is None and config.wind_model == "none":
        wind_curve, curve_source = NoWind(), "none (no wind model)"
    elif wind_curve is None:
        raise AnalysisError(f"wind model {config.wind_model!r} needs the caller to pass its curves")
    model = Model.of(vessel, wind_curve)
    drive = make_drive(t, eta, nu, thrust, wind, vessel.T, dt, config.init)
    L = vessel.length_pp_m
    memory = int(round(config.bias_memory_s / dt))
    err = equation_error(model, drive) if config.bias else None

    def bias_for(starts, usable=valid):
        return trailing_bias(err, usable, starts, memory) if config.bias else None

    def bias_with_failure(starts, effectiveness):
        """The bias learnt with a failure in the model (thrusters delivering `effectiveness` of their command)."""
        if not config.bias:
            return None
        missing = ((1.0 - effectiveness)[None, :] * drive.thrust) @ drive.T.T
        return trailing_bias(err + missing, valid, starts, memory)

    validation = _validate(model, drive, valid, fit_end, cal_end, S, bias_for)
    cal_step = S - 1 if config.threshold == "mu_k_sigma" else max(1, int(round(CALIBRATION_ENVELOPE_STEP_S / dt)))
    # Calibration windows see the bias as operation does: learnt from the past only, never from themselves.
    cal_lo = min(memory, max(0, cal_end - 2 * S)) if config.bias else 0
    cal_starts = valid_starts(valid, S, cal_step, cal_lo, cal_end - S + 1)
    if len(cal_starts) < 3:
        raise AnalysisError(f"{voyage.path}: too few usable windows in the calibration span to set a threshold")
    r_cal = window_residuals(model, drive, cal_starts, S, config, L, bias_for(cal_starts))
    threshold = calibrate(r_cal, config)
    misfit0 = float(np.mean((r_cal**2).mean(axis=1)))

    starts = valid_starts(valid, S, step)
    if not len(starts):
        raise AnalysisError(f"{voyage.path}: no stretch of {config.window_s:.0f} s without gaps to analyse")

    def residual_fn(st, b):
        return window_residuals(model, drive, st, S, config, L, b)

    def bias_excluding(st, excluded):
        usable = valid & ~excluded[:n] if len(excluded) >= n else valid & ~np.pad(excluded, (0, n - len(excluded)))
        return bias_for(st, usable)

    rule = AlarmRule(config.cusum_reference, config.cusum_limit, config.end_after_clean_windows)
    run = _Run(voyage, config, model, drive, S, step, misfit0)
    isolations: dict[EpisodeSpan, Isolation] = {}

    def isolate(span: EpisodeSpan, verdicts: WindowVerdicts) -> Isolation:
        if span not in isolations:
            isolations[span] = _isolation(span, verdicts, run)
        return isolations[span]

    def persistent(span: EpisodeSpan, verdicts: WindowVerdicts) -> bool:
        """An alarm from accumulated evidence alone (no window over the limit) that is over within
        `config.cusum_min_duration_s` is a passing disturbance, not a failure."""
        if span.end_sample is None or np.any(verdicts.ratio_max[span.first: span.last + 1] > 1.0):
            return True
        return (span.end_sample - span.detected_sample) * dt >= config.cusum_min_duration_s

    def confirmed(span: EpisodeSpan, verdicts: WindowVerdicts) -> bool:
        return persistent(span, verdicts) and isolate(span, verdicts).explained >= config.min_explained

    v, spans = detect_episodes(residual_fn, starts, threshold, step, S, rule, bias_excluding if config.bias else None,
                               confirmed if config.min_explained > 0 or config.cusum_min_duration_s > 0 else None)
    found = [(span, isolate(span, v)) for span in spans]
    if config.isolation == "posterior" and config.later_failures:
        for span, iso in list(found):
            found += _later_failures(span, iso, v, run, threshold, rule, bias_with_failure)
    found.sort(key=lambda si: si[0].detected_sample)
    episodes = tuple(_episode(span, iso, config, voyage) for span, iso in found)
    return Analysis(voyage, config, fit, validation, threshold, v, S, step, episodes,
                    float(t[cal_end - 1]), voyage.warnings, model, drive, curve_source)


@dataclass(frozen=True)
class _Run:
    """What every isolation step of one analysis shares: the voyage, the method, the model and its inputs, the
    window length and spacing (samples) and the fault-free misfit per window."""

    voyage: Voyage
    config: MethodConfig
    model: Model
    drive: Drive
    S: int
    step: int
    misfit0: float


def _isolation(span: EpisodeSpan, v: WindowVerdicts, run: _Run) -> Isolation:
    """Isolation of one episode: the paper's from t_d, or the posterior over the episode's windows."""
    voyage, config = run.voyage, run.config
    if config.isolation == "paper":
        horizon = int(round(config.isolation_horizon_s / voyage.dt)) + 1
        horizon = min(horizon, voyage.frame.height - span.detected_sample)
        return paper_isolation(run.model, run.drive, span.detected_sample, max(horizon, 2), config,
                               voyage.vessel.length_pp_m)
    return _posterior(v, span.first, span.last + 1, run)


def _windows_per_length(S: int, step: int) -> int:
    """How many window starts one window length spans: every `per`-th window does not overlap the last."""
    return max(1, int(round((S - 1) / step)))


def _posterior(v: WindowVerdicts, lo: int, hi: int, run: _Run, base: np.ndarray | None = None,
               bias: np.ndarray | None = None) -> Isolation:
    """Posterior isolation over non-overlapping windows among v's windows lo..hi-1, at most
    `config.isolation_windows` of them; `bias` (3,) replaces the windows' own bias."""
    config = run.config
    idx = np.arange(lo, hi, _windows_per_length(run.S, run.step))[: config.isolation_windows]
    if config.bias:
        bias = v.bias[idx] if bias is None else np.broadcast_to(bias, (len(idx), 3))
    else:
        bias = None
    return posterior_isolation(run.model, run.drive, v.starts[idx], run.S, config, run.voyage.vessel.length_pp_m,
                               bias, run.misfit0, base)


def _later_failures(span: EpisodeSpan, iso: Isolation, v: WindowVerdicts, run: _Run, threshold: Threshold,
                    rule: AlarmRule, bias_with_failure, depth: int = 2) -> list[tuple[EpisodeSpan, Isolation]]:
    """A second failure while an episode lasts: the later windows of the episode are judged with the isolated
    failure in the model; where that model stops explaining them, a new episode starts and is isolated with
    the first failure as its baseline."""
    if depth == 0:
        return []
    voyage, config, S = run.voyage, run.config, run.S
    best = int(np.argmax(iso.probabilities))
    base = np.ones(len(voyage.vessel.names)) if iso.base is None else iso.base.copy()
    base[best] = iso.effectiveness[best]  # already a fraction of the command, earlier failures included
    first = span.first + _windows_per_length(S, run.step) * config.isolation_windows  # after the fitted windows
    end = len(v.starts) if span.end_sample is None else int(np.searchsorted(v.starts, span.end_sample))
    if first >= end:
        return []
    idx = np.arange(first, end)
    bias = bias_with_failure(v.starts[idx], base)
    # The first failure's effectiveness, re-estimated on these later windows: its command may have grown since
    # (the DP controller asks more of a thruster that does not deliver), so a small error in the first estimate
    # would otherwise grow into a misfit that looks like a second failure.
    levels = np.unique(np.concatenate([[base[best]], np.asarray(config.effectiveness_grid)]))
    bases = np.tile(base, (len(levels), 1))
    bases[:, best] = levels
    r_all = mode_residuals(run.model, run.drive, v.starts[idx], S, bases, bias, config.residual,
                           voyage.vessel.length_pp_m)[1]  # (B, levels, S)
    m_best = int(np.argmin(np.mean(r_all**2, axis=(0, 2))))
    base[best] = levels[m_best]
    r = r_all[:, m_best]
    ratio = threshold.ratio(r)
    onset = first_alarm(ratio.max(axis=1), rule)
    if onset is None:
        return []
    k = int(idx[onset[0]])
    over = ratio[onset[0]] > 1.0
    detected = int(v.starts[k] + (int(over.argmax()) if onset[1] else S - 1))
    new_span = EpisodeSpan(k, span.last if span.last >= k else end - 1, detected, span.end_sample)
    frozen = None if bias is None else bias[onset[0]]  # learnt up to the new onset, with the first failure
    new_iso = _posterior(v, k, end, run, base, frozen)
    if new_iso.explained < config.min_explained:
        return []
    groups = voyage.vessel.groups
    again = int(np.argmax(new_iso.probabilities))
    undecided = iso.probabilities[best] < config.decide_probability
    if again == best or (undecided and groups[again] == groups[best]):
        return []  # the first failure, not a new one: its thruster could not be told from its partner
    return [(new_span, new_iso), *_later_failures(new_span, new_iso, v, run, threshold, rule, bias_with_failure,
                                                  depth - 1)]


def _episode(span: EpisodeSpan, iso: Isolation, config: MethodConfig, voyage: Voyage) -> Episode:
    vessel = voyage.vessel
    names, groups = vessel.names, vessel.groups
    p = iso.probabilities
    best = int(np.argmax(p))
    group = groups[best]
    group_p = float(sum(pi for pi, g in zip(p, groups, strict=True) if g == group))
    decided = config.isolation == "paper" or p[best] >= config.decide_probability
    eff = float(iso.effectiveness[best]) if np.isfinite(iso.effectiveness[best]) else None
    t = voyage.t_s
    return Episode(
        detected_at_s=float(t[span.detected_sample]),
        ended_at_s=None if span.end_sample is None else float(t[span.end_sample]),
        thruster=names[best] if decided else None,
        group=group,
        probabilities={nm: float(pi) for nm, pi in zip(names, p, strict=True)},
        group_probability=group_p,
        effectiveness=eff,
        isolation=iso,
        span=span,
    )

