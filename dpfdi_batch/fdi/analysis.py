"""One voyage analysed end to end: calibration (fdi/calibration.py), detection, episodes, isolation.

Pure: takes a Voyage and a MethodConfig, returns an Analysis; no files, no printing, no clock.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..errors import AnalysisError
from ..ingest.voyage import Voyage
from ..model.dynamics import Model
from ..model.windfit import WindFit, WindPrior
from ..model.windows import Drive, mode_residuals, mode_signatures, valid_starts
from .baseline import BaselineHealth, baseline_health
from .calibration import MIN_USABLE_SHARE, Calibration, Validation, bias_samples, calibrate_voyage, fit_warnings
from .detection import (
    SEQUENTIAL_LOOKAHEAD_S,
    AlarmRule,
    EpisodeSpan,
    SequentialAlarms,
    Threshold,
    WindowVerdicts,
    detect_episodes,
    first_alarm,
    lookahead_s,
    short_past_scale,
    trailing_bias,
    window_residuals,
)
from .excursion import excursion_samples
from .health import ThrusterHealth, thruster_health
from .isolation import (
    Isolation,
    gain_misfit,
    mode_misfits,
    paper_isolation,
    posterior_isolation,
    posterior_modes,
)
from .methods import MethodConfig, check_config

CONTAMINATED_SHARE = 0.05  # more calibration windows than this over the threshold: say the calibration was spoilt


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
    onset_s: float | None = None  # the failure's estimated start, and the interval it lies in
    onset_interval_s: tuple[float, float] | None = None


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
    calibration: Calibration | None = None
    health: ThrusterHealth | None = None
    detect_between: tuple[float, float] | None = None  # s since the log's start: the window detection looked at
    baseline: BaselineHealth | None = None  # effectiveness against the vessel's baseline wind curves
    transients: tuple[Episode, ...] = ()  # alarms confirmed as failures but over within min_duration_s of their
    # detection, so not episodes: a passing disturbance, or a thruster that tripped and came back that soon


def episode_mask(n: int, spans, starts: np.ndarray) -> np.ndarray:
    """Samples from the start of each episode's first window to its end (the log's end while it lasts)."""
    out = np.zeros(n, dtype=bool)
    for sp in spans:
        out[int(starts[sp.first]): n if sp.end_sample is None else sp.end_sample] = True
    return out


def analyze_voyage(voyage: Voyage, config: MethodConfig, wind_curve=None, wind_prior: WindPrior | None = None,
                   detect_between: tuple[float, float] | None = None) -> Analysis:
    """Run the configured method on a voyage. `wind_curve` overrides the fit (ablations: true curves);
    `wind_prior` replaces the fit's Blendermann prior (the vessel's last good fit). With a whole-log calibration,
    each pass after the first calibrates again without the episodes the pass before found. `detect_between`
    (s since the log's start): only the episodes that overlap it are reported; the whole voyage given is analysed,
    so that a failure just before the window is left out of the calibration and the bias there as for a whole log."""
    check_config(config)
    config = learn_bias_memory(voyage, config, wind_curve, wind_prior)
    n = voyage.frame.height
    passes = config.calibration_passes if config.calibration == "whole" else 1
    # An episode too short to report still marks a span the next calibration leaves out (a failure's first windows
    # may come back below the limit before it shows for good): the passes before the last keep every episode.
    relaxed = replace(config, min_duration_s=0.0) if passes > 1 and config.min_duration_s > 0 else config
    cal = calibrate_voyage(voyage, config, wind_curve, wind_prior)
    v, found, short, S, step = _detect(voyage, relaxed, cal)
    as_configured = relaxed is config  # the last detection ran with the method as given
    for k in range(passes - 1):
        excluded = episode_mask(n, [sp for sp, _ in found], v.starts)
        if not excluded.any():
            as_configured = True  # no episode even of any length: none with the least length either
            break
        if (voyage.valid & ~excluded).mean() < MIN_USABLE_SHARE:
            break  # too little left to calibrate on: the first calibration stands
        cal = calibrate_voyage(voyage, config, wind_curve, wind_prior, excluded)
        as_configured = k == passes - 2
        v, found, short, S, step = _detect(voyage, config if as_configured else relaxed, cal)
    if not as_configured:
        v, found, short, S, step = _detect(voyage, config, cal)
    warnings = [*voyage.warnings, *([] if cal.fit is None else fit_warnings(cal.fit, voyage))]
    if cal.trimmed > CONTAMINATED_SHARE * (cal.windows + cal.trimmed):
        warnings.append(f"calibration looked contaminated: {cal.trimmed} of {cal.windows + cal.trimmed} calibration "
                        "windows exceeded the threshold set on the others and were left out of it")
    episodes = tuple(_episode(span, iso, config, voyage, v.starts) for span, iso in found)
    transients = tuple(_episode(span, iso, config, voyage, v.starts) for span, iso in short)
    if detect_between is not None:
        lo, hi = detect_between

        def inside(e: Episode) -> bool:
            return e.detected_at_s <= hi and (e.ended_at_s is None or e.ended_at_s > lo)

        episodes, transients = tuple(filter(inside, episodes)), tuple(filter(inside, transients))
    analysis = Analysis(voyage, config, cal.fit, cal.validation, cal.threshold, v, S, step, episodes, cal.end_s,
                        tuple(warnings), cal.model, cal.drive, cal.curve_source, cal, detect_between=detect_between,
                        transients=transients)
    return replace(analysis, health=thruster_health(analysis))


def learn_bias_memory(voyage: Voyage, config: MethodConfig, wind_curve=None,
                      wind_prior: WindPrior | None = None) -> MethodConfig:
    """The method with bias_memory_s set to the candidate of `bias_memories` whose calibration windows the healthy
    model fits best (least mean square residual of the windows the envelope keeps), on the voyage's own wind fit;
    a candidate the log is too short for is passed over. Unchanged without candidates."""
    if not config.bias or not config.bias_memories:
        return config
    probe = replace(config, glr_ratio=0.0)  # the windows' misfit does not depend on the sequential test: left out
    first = calibrate_voyage(voyage, probe, wind_curve, wind_prior)
    curve = first.model.wind_curve  # nor does the wind fit on the bias memory: made once
    best, best_misfit = config.bias_memory_s, first.misfit0
    for memory in config.bias_memories:
        if memory == config.bias_memory_s:
            continue
        try:
            misfit = calibrate_voyage(voyage, replace(probe, bias_memory_s=memory), curve).misfit0
        except AnalysisError:
            continue
        if misfit < best_misfit:
            best, best_misfit = memory, misfit
    return replace(config, bias_memory_s=best)


def with_baseline(analysis: Analysis, curve) -> Analysis:
    """The analysis with each thruster group's effectiveness against `curve`, the vessel's baseline wind curves."""
    vessel = analysis.voyage.vessel
    return replace(analysis, baseline=baseline_health(Model.of(vessel, curve), analysis.drive, analysis.voyage.valid,
                                                      vessel))


def _detect(voyage: Voyage, config: MethodConfig, cal: Calibration):
    """Detection and isolation on a calibration: the window verdicts, the episodes with their isolation, the
    confirmed alarms rejected as too short (one per disturbance, none inside an episode) with theirs, the window
    length and spacing in samples."""
    dt, n = voyage.dt, voyage.frame.height
    S = int(round(config.window_s / dt)) + 1
    step = max(1, int(round(config.step_s / dt)))
    valid = voyage.valid
    model, drive, err, threshold = cal.model, cal.drive, cal.err, cal.threshold
    L = voyage.vessel.length_pp_m
    memory, least = bias_samples(config, dt)

    def bias_for(starts, usable=valid, least=least):
        return trailing_bias(err, usable, starts, memory, least) if config.bias else None

    starts = valid_starts(valid, S, step)
    if not len(starts):
        raise AnalysisError(f"{voyage.path}: no stretch of {config.window_s:.0f} s without gaps to analyse")

    def residual_fn(st, b):
        return window_residuals(model, drive, st, S, config, L, b)

    def usable_outside(excluded):
        return valid & ~excluded[:n] if len(excluded) >= n else valid & ~np.pad(excluded, (0, n - len(excluded)))

    def bias_excluding(st, excluded, restarted=False):
        """The bias outside the excluded samples; `restarted`: the past before them is stale, and windows with
        less than the memory after them learn it from the memory's worth of samples that follow."""
        return bias_for(st, usable_outside(excluded), None if restarted else least)

    def restart_scale(st, excluded):
        return short_past_scale(usable_outside(excluded), st, memory, config.bias_short_margin)

    rule = AlarmRule(config.cusum_reference, config.cusum_limit, config.end_after_clean_windows)
    run = _Run(voyage, config, model, drive, S, step, cal.misfit0, err)

    def bias_with_failure(starts, effectiveness):
        """The bias learnt with a failure in the model (thrusters delivering `effectiveness` of their command)."""
        return mode_biases(run, starts, effectiveness[None])[:, 0] if config.bias else None

    isolations: dict[EpisodeSpan, Isolation] = {}

    def isolate(span: EpisodeSpan, verdicts: WindowVerdicts) -> Isolation:
        if span not in isolations:
            isolations[span] = _isolation(span, verdicts, run)
        return isolations[span]

    def persistent(span: EpisodeSpan, verdicts: WindowVerdicts) -> bool:
        """An alarm from accumulated evidence alone (no window over the limit) that is over within
        `config.cusum_min_duration_s` is a passing disturbance, not a failure."""
        return (bool(np.any(verdicts.ratio_max[span.first: span.last + 1] > 1.0))
                or not _over_within(span.detected_sample, span.end_sample, dt, config.cusum_min_duration_s))

    def confirmed(span: EpisodeSpan, verdicts: WindowVerdicts) -> bool:
        if not persistent(span, verdicts):
            return False
        iso = isolate(span, verdicts)
        if iso.explained < config.min_explained:
            return False
        return not (config.gain_grid and config.isolation == "posterior" and _gain_explains(span, verdicts, run, iso))

    def lasting(span: EpisodeSpan, verdicts: WindowVerdicts, after: int | None = None) -> int | None:
        """First window after the episode's end (or after window `after`) from which `end_after` windows in a row
        fit the healthy model as well as the isolated failure (misfit ratio at least `back_ratio`) and, with
        `back_min_signature`, the failure would have shown in them (a thruster commanded near nothing, or a model
        that differs little from the healthy one, is no evidence that it is back); None while no such run is seen.
        An alarm that windows of any signature end within `min_duration_s` of its detection stays a passing
        disturbance (dropped by `final`): the signature, and `standing_back_ratio`, are asked of the end of an
        episode that stands."""
        iso = isolate(span, verdicts)
        base, failed = iso.reference(), iso.failure()
        later = np.arange(span.last + 1 if after is None else after, len(verdicts.starts))
        if not len(later):
            return None
        b = None if not config.bias else np.broadcast_to(verdicts.bias[span.first], (len(later), 3))
        pred, r = mode_residuals(model, drive, verdicts.starts[later], S, np.vstack([base, failed]), b,
                                 config.residual, L)
        J = (r**2).mean(axis=2)  # (B, 2) healthy, failed

        def first_run(back: np.ndarray) -> int | None:
            settled = np.convolve(back.astype(int), np.ones(rule.end_after, dtype=int), "valid") == rule.end_after
            hit = np.flatnonzero(settled)
            return int(later[hit[0]]) if len(hit) else None

        anywhere = first_run(J[:, 1] >= config.back_ratio * J[:, 0])
        standing_ratio = max(config.back_ratio, config.standing_back_ratio)
        if anywhere is None or (config.back_min_signature <= 0 and standing_ratio == config.back_ratio):
            return anywhere
        end = int(verdicts.starts[anywhere]) if span.end_sample is None else max(span.end_sample,
                                                                                  int(verdicts.starts[anywhere]))
        if _over_within(span.detected_sample, end, dt, config.min_duration_s):
            return anywhere
        shows = (mode_signatures(pred, config.residual, L)[:, 0] ** 2).mean(axis=1) >= (
            config.back_min_signature * cal.misfit0)
        return first_run((J[:, 1] >= standing_ratio * J[:, 0]) & shows)

    def unsettled(span: EpisodeSpan, verdicts: WindowVerdicts) -> int | None:
        """Where an episode that never fits the healthy model again ends all the same: the healthy model explains
        its windows as well as the isolated failure, judged from the first window after those isolation fitted."""
        return lasting(span, verdicts, _after_isolation_windows(span, S, step, config))

    too_short: list[EpisodeSpan] = []
    off_station = excursion_samples(voyage) if config.excursion_episodes else np.zeros(n, dtype=bool)

    def final(span: EpisodeSpan, verdicts: WindowVerdicts) -> bool:
        """An episode with its end known: long enough (or the vessel went off station during it), and still
        confirmed on the windows it now spans."""
        went_off = off_station[verdicts.starts[span.first]: (n if span.end_sample is None else span.end_sample + 1)]
        if _over_within(span.detected_sample, span.end_sample, dt, config.min_duration_s) and not went_off.any():
            isolate(span, verdicts)  # as it was confirmed: what the summary says of it
            if not too_short or too_short[-1].end_sample < span.detected_sample:  # the scan raises one again
                too_short.append(span)  # from the next window while the disturbance lasts: keep the first
            return False
        return not config.confirm_final or confirmed(span, verdicts)

    end_anyway = unsettled if config.end_unsettled and config.back_ratio > 0 else None
    scale = short_past_scale(valid, starts, memory, config.bias_short_margin) if config.bias else None
    v, spans = detect_episodes(residual_fn, starts, threshold, step, S, rule, bias_excluding if config.bias else None,
                               confirmed if config.min_explained > 0 or config.cusum_min_duration_s > 0 else None,
                               lasting if config.back_ratio > 0 else None, scale, end_anyway,
                               restart_scale if config.bias else None,
                               final if config.min_duration_s > 0 or config.confirm_final else None,
                               _sequential_alarms(cal, config, dt), _window_lookahead(config, dt))
    found = [(span, isolate(span, v)) for span in spans]
    if config.isolation == "posterior" and config.later_failures:
        for span, iso in list(found):
            found += _later_failures(span, iso, v, run, threshold, rule, bias_with_failure)
    found.sort(key=lambda si: si[0].detected_sample)
    if config.isolation == "posterior" and config.episode_isolation_windows > config.isolation_windows:
        found = [(sp, _whole_isolation(sp, iso, found, v, run)) for sp, iso in found]
    short = [(sp, isolations[sp]) for sp in too_short
             if not any(sp.detected_sample < (f.end_sample if f.end_sample is not None else np.inf)
                        and sp.end_sample > f.detected_sample for f, _ in found)]
    return v, found, short, S, step


def _window_lookahead(config: MethodConfig, dt: float) -> int:
    """Samples past its start before a window's alarm is known (detection.lookahead_s)."""
    return int(round(lookahead_s(config.init, config.bias) / dt))


GLR_QUIET_MEMORIES = 3.0  # after an episode, the sequential test counts onsets this many of its memories after the end


def _sequential_alarms(cal: Calibration, config: MethodConfig, dt: float) -> SequentialAlarms | None:
    """The samples where the sequential test of a loss rises over its limit, and the onset it found at each."""
    if cal.loss is None:
        return None
    at = cal.loss.crossings(cal.loss_limit)
    known = np.minimum(at + int(round(SEQUENTIAL_LOOKAHEAD_S / dt)), len(cal.loss.statistic) - 1)
    return SequentialAlarms(known, cal.loss.onset[at], int(round(GLR_QUIET_MEMORIES * config.glr_memory_s / dt)))


def _over_within(detected_sample: int, end_sample: int | None, dt: float, least_s: float) -> bool:
    """An episode (or alarm) whose end is known and came sooner than `least_s` after its detection."""
    return end_sample is not None and (end_sample - detected_sample) * dt < least_s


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
    err: np.ndarray | None  # (n, 3) equation error the bias learns from (None without a bias)


def _isolation(span: EpisodeSpan, v: WindowVerdicts, run: _Run) -> Isolation:
    """Isolation of one episode: the paper's from t_d, or the posterior over the episode's windows."""
    voyage, config = run.voyage, run.config
    if config.isolation == "paper":
        horizon = int(round(config.isolation_horizon_s / voyage.dt)) + 1
        horizon = min(horizon, voyage.frame.height - span.detected_sample)
        return paper_isolation(run.model, run.drive, span.detected_sample, max(horizon, 2), config,
                               voyage.vessel.length_pp_m)
    return _posterior(v, span.first, span.last + 1, run)


def _gain_explains(span: EpisodeSpan, v: WindowVerdicts, run: _Run, iso: Isolation) -> bool:
    """Whether a thruster delivering more than commanded explains the episode's isolation windows better than its
    best loss: the return of a thruster whose loss the bias had learnt, not a new failure."""
    config = run.config
    idx = isolation_windows(span.first, span.last + 1, run.S, run.step, config.isolation_windows)
    bias = v.bias[idx] if config.bias else None
    J = gain_misfit(run.model, run.drive, v.starts[idx], run.S, config, run.voyage.vessel.length_pp_m, bias)
    return J < float(iso.score.min())


def _windows_per_length(S: int, step: int) -> int:
    """How many window starts one window length spans: every `per`-th window does not overlap the last."""
    return max(1, int(round((S - 1) / step)))


def _after_isolation_windows(span: EpisodeSpan, S: int, step: int, config: MethodConfig) -> int:
    """Index of the first window after those an episode's posterior isolation fitted."""
    return span.first + _windows_per_length(S, step) * config.isolation_windows


def isolation_windows(lo: int, hi: int, S: int, step: int, limit: int) -> np.ndarray:
    """Indices, among the verdicts' windows lo..hi-1, of the non-overlapping ones isolation uses (at most `limit`)."""
    return np.arange(lo, hi, _windows_per_length(S, step))[:limit]


def _whole_isolation(span: EpisodeSpan, iso: Isolation, found, v: WindowVerdicts, run: _Run) -> Isolation:
    """The isolation of a main-scan episode that lasts to the log's end over its windows up to a later failure's
    first window, at most `episode_isolation_windows` of them: all its evidence, where detection judged it on its
    first windows. The first `isolation_windows` keep the bias frozen at the onset; on the later ones that bias has
    gone stale (the current and the wave drift have moved on), so each mode takes the bias learnt with it in the
    model instead. An episode that ended keeps its first windows: its stated end may come minutes after the thruster
    is back (or before), and windows of a thruster back would be taken for another's loss."""
    config = run.config
    if iso.base is not None or span.end_sample is not None:
        return iso
    hi = span.last + 1
    for other, _ in found:
        if span.first < other.first < hi:
            hi = other.first
    idx = isolation_windows(span.first, hi, run.S, run.step, config.episode_isolation_windows)
    if len(idx) <= config.isolation_windows:
        return iso
    N = len(run.voyage.vessel.names)
    modes = posterior_modes(np.ones(N), config)
    bias = None
    early, later = idx[: config.isolation_windows], idx[config.isolation_windows:]
    if config.bias:
        frozen = np.broadcast_to(v.bias[early][:, None], (len(early), len(modes), 3))
        bias = np.concatenate([frozen, mode_biases(run, v.starts[later], modes)])
    segments = np.repeat([0, 1], [len(early), len(later)])  # frozen bias, then each mode's own
    return posterior_isolation(run.model, run.drive, v.starts[idx], run.S, config, run.voyage.vessel.length_pp_m,
                               bias, run.misfit0, segments=segments)


def mode_biases(run: _Run, starts: np.ndarray, modes: np.ndarray) -> np.ndarray:
    """(B, M, 3) the bias each window learns over its trailing memory with each mode (M, N) in the model: linear in
    the missing force, so one trailing mean of the equation error and one of each thruster's force suffice."""
    memory, least = bias_samples(run.config, run.voyage.dt)
    valid = run.voyage.valid
    b0 = trailing_bias(run.err, valid, starts, memory, least)  # (B, 3)
    per = np.stack([trailing_bias(f, valid, starts, memory, least) for f in run.drive.forces_each()],
                   axis=1)  # (B, N, 3)
    return b0[:, None] + np.einsum("mj,bjk->bmk", 1.0 - modes, per)


def _posterior(v: WindowVerdicts, lo: int, hi: int, run: _Run, base: np.ndarray | None = None,
               bias: np.ndarray | None = None) -> Isolation:
    """Posterior isolation over non-overlapping windows among v's windows lo..hi-1, at most
    `config.isolation_windows` of them; `bias` (3,) replaces the windows' own bias."""
    config = run.config
    idx = isolation_windows(lo, hi, run.S, run.step, config.isolation_windows)
    if config.bias:
        bias = v.bias[idx] if bias is None else np.broadcast_to(bias, (len(idx), 3))
    else:
        bias = None
    return posterior_isolation(run.model, run.drive, v.starts[idx], run.S, config, run.voyage.vessel.length_pp_m,
                               bias, run.misfit0, base)


def _misfit(v: WindowVerdicts, lo: int, hi: int, run: _Run, effectiveness: np.ndarray,
            bias: np.ndarray | None) -> float:
    """Mean squared misfit per window of one failure mode (N,) over the windows posterior isolation takes among
    v's windows lo..hi-1, the bias held at `bias` (3,): the score a posterior isolation gives that mode."""
    idx = isolation_windows(lo, hi, run.S, run.step, run.config.isolation_windows)
    b = None if bias is None else np.broadcast_to(bias, (len(idx), 3))
    return float(mode_misfits(run.model, run.drive, v.starts[idx], run.S, effectiveness[None], b, run.config,
                              run.voyage.vessel.length_pp_m)[0])


def _later_failures(span: EpisodeSpan, iso: Isolation, v: WindowVerdicts, run: _Run, threshold: Threshold,
                    rule: AlarmRule, bias_with_failure, depth: int = 2) -> list[tuple[EpisodeSpan, Isolation]]:
    """A second failure while an episode lasts: the later windows of the episode are judged with the isolated
    failure in the model; where that model stops explaining them, a new episode starts and is isolated with
    the first failure as its baseline."""
    if depth == 0:
        return []
    voyage, config, S = run.voyage, run.config, run.S
    best = int(np.argmax(iso.probabilities))
    base = iso.failure()  # already a fraction of the command, earlier failures included
    first = _after_isolation_windows(span, S, run.step, config)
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
    ratio = threshold.ratio(r, v.limit_scale[idx])
    onset = first_alarm(ratio.max(axis=1), rule)
    if onset is None:
        return []
    k = int(idx[onset[0]])
    over = ratio[onset[0]] > 1.0
    detected = int(v.starts[k] + (max(int(over.argmax()), _window_lookahead(config, voyage.dt)) if onset[1] else S - 1))
    new_span = EpisodeSpan(k, span.last if span.last >= k else end - 1, detected, span.end_sample,
                           alarm="later failure")
    if _over_within(detected, span.end_sample, voyage.dt, config.min_duration_s):
        return []  # over too soon to be an episode, as for the main scan: most often the first thruster back
    frozen = None if bias is None else bias[onset[0]]  # learnt up to the new onset, with the first failure
    new_iso = _posterior(v, k, end, run, base, frozen)
    if new_iso.explained < config.min_explained:
        return []
    if config.later_unless_back:
        back = base.copy()
        back[best] = 1.0 if iso.base is None else iso.base[best]
        if _misfit(v, k, end, run, back, frozen) <= float(new_iso.score.min()):
            return []  # the first thruster back (a recovery the episode end has not caught up with), not a failure
    groups = voyage.vessel.groups
    again = int(np.argmax(new_iso.probabilities))
    undecided = iso.probabilities[best] < config.decide_probability
    if again == best or (undecided and groups[again] == groups[best]):
        return []  # the first failure, not a new one: its thruster could not be told from its partner
    return [(new_span, new_iso), *_later_failures(new_span, new_iso, v, run, threshold, rule, bias_with_failure,
                                                  depth - 1)]


def _episode(span: EpisodeSpan, iso: Isolation, config: MethodConfig, voyage: Voyage,
             verdicts_starts: np.ndarray) -> Episode:
    vessel = voyage.vessel
    names, groups = vessel.names, vessel.groups
    p = iso.probabilities
    best = int(np.argmax(p))
    group_p = float(sum(pi for pi, g in zip(p, groups, strict=True) if g == groups[best]))
    decided = config.isolation == "paper" or p[best] >= config.decide_probability
    # a group is named only when it is decided too: a group of one is its thruster, named at the same probability
    group = groups[best] if config.isolation == "paper" or group_p >= config.decide_probability else None
    eff = float(iso.effectiveness[best]) if np.isfinite(iso.effectiveness[best]) else None
    t = voyage.t_s
    onset = interval = None
    if span.rise is not None:
        starts = verdicts_starts
        onset = float(min(t[starts[span.rise]], t[span.detected_sample]))
        interval = (float(min(t[starts[span.earliest]], onset)), float(t[span.detected_sample]))
    return Episode(
        onset_s=onset,
        onset_interval_s=interval,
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

