"""One voyage analysed end to end: calibration (fdi/calibration.py), detection, episodes, isolation.

Pure: takes a Voyage and a MethodConfig, returns an Analysis; no files, no printing, no clock.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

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

if TYPE_CHECKING:  # fdi.reserve builds on this module's Analysis
    from .reserve import VoyageReserve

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
    reserve: VoyageReserve | None = None  # the station-keeping reserve over the log and at each episode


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
    # the windows' misfit does not depend on the sequential tests: left out
    probe = replace(config, glr_ratio=0.0, slow_glr_ratio=0.0)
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
    judge = _Judge.of(voyage, config, cal)
    v, spans = judge.scan()
    found = judge.with_later_failures([(span, judge.isolate(span, v)) for span in spans], v)
    return v, found, judge.shorter_alarms(found), judge.S, judge.step


class _Judge:
    """The rules that make window verdicts into episodes for one voyage and calibration, as the callbacks
    detection.detect_episodes asks (confirmed, lasting, unsettled, final, the biases), with the isolation of
    each span worked out once and the alarms found too short kept."""

    def __init__(self, voyage: Voyage, config: MethodConfig, cal: Calibration, S: int, step: int,
                 starts: np.ndarray) -> None:
        self.voyage, self.config, self.cal, self.S, self.step, self.starts = voyage, config, cal, S, step, starts
        self.n, self.dt = voyage.frame.height, voyage.dt
        self.memory, self.least = bias_samples(config, voyage.dt)
        self.rule = AlarmRule(config.cusum_reference, config.cusum_limit, config.end_after_clean_windows)
        self.run = _Run(voyage, config, cal.model, cal.drive, S, step, cal.misfit0, cal.err)
        self.isolations: dict[EpisodeSpan, Isolation] = {}
        self.too_short: list[EpisodeSpan] = []
        self.off_station = (excursion_samples(voyage) if config.excursion_episodes
                            else np.zeros(self.n, dtype=bool))

    @classmethod
    def of(cls, voyage: Voyage, config: MethodConfig, cal: Calibration) -> _Judge:
        S = int(round(config.window_s / voyage.dt)) + 1
        step = max(1, int(round(config.step_s / voyage.dt)))
        starts = valid_starts(voyage.valid, S, step)
        if not len(starts):
            raise AnalysisError(f"{voyage.path}: no stretch of {config.window_s:.0f} s without gaps to analyse")
        return cls(voyage, config, cal, S, step, starts)

    def scan(self) -> tuple[WindowVerdicts, list[EpisodeSpan]]:
        """detect_episodes with the callbacks the method asks for."""
        c, bias = self.config, self.config.bias
        scale = short_past_scale(self.voyage.valid, self.starts, self.memory, c.bias_short_margin) if bias else None
        return detect_episodes(
            self.residuals, self.starts, self.cal.threshold, self.step, self.S, self.rule,
            self.bias_excluding if bias else None,
            self.confirmed if c.min_explained > 0 or c.cusum_min_duration_s > 0 else None,
            self.lasting if c.back_ratio > 0 else None, scale,
            self.unsettled if c.end_unsettled and c.back_ratio > 0 else None,
            self.restart_scale if bias else None,
            self.final if c.min_duration_s > 0 or c.confirm_final else None,
            _sequential_alarms(self.cal, c, self.dt), _window_lookahead(c, self.dt))

    def residuals(self, starts: np.ndarray, bias) -> np.ndarray:
        return window_residuals(self.cal.model, self.cal.drive, starts, self.S, self.config,
                                self.voyage.vessel.length_pp_m, bias)

    def _usable_outside(self, excluded: np.ndarray) -> np.ndarray:
        valid, n = self.voyage.valid, self.n
        return valid & ~excluded[:n] if len(excluded) >= n else valid & ~np.pad(excluded, (0, n - len(excluded)))

    def bias_excluding(self, starts: np.ndarray, excluded: np.ndarray, restarted: bool = False):
        """The bias outside the excluded samples; `restarted`: the past before them is stale, and windows with
        less than the memory after them learn it from the memory's worth of samples that follow."""
        if not self.config.bias:
            return None
        return trailing_bias(self.cal.err, self._usable_outside(excluded), starts, self.memory,
                             None if restarted else self.least)

    def restart_scale(self, starts: np.ndarray, excluded: np.ndarray) -> np.ndarray:
        return short_past_scale(self._usable_outside(excluded), starts, self.memory, self.config.bias_short_margin)

    def bias_with_failure(self, starts: np.ndarray, effectiveness: np.ndarray):
        """The bias learnt with a failure in the model (thrusters delivering `effectiveness` of their command)."""
        return mode_biases(self.run, starts, effectiveness[None])[:, 0] if self.config.bias else None

    def isolate(self, span: EpisodeSpan, verdicts: WindowVerdicts) -> Isolation:
        if span not in self.isolations:
            self.isolations[span] = _isolation(span, verdicts, self.run)
        return self.isolations[span]

    def persistent(self, span: EpisodeSpan, verdicts: WindowVerdicts) -> bool:
        """An alarm from accumulated evidence alone (no window over the limit) that is over within
        `config.cusum_min_duration_s` is a passing disturbance, not a failure."""
        return (bool(np.any(verdicts.ratio_max[span.first: span.last + 1] > 1.0))
                or not _over_within(span.detected_sample, span.end_sample, self.dt, self.config.cusum_min_duration_s))

    def confirmed(self, span: EpisodeSpan, verdicts: WindowVerdicts) -> bool:
        c = self.config
        if not self.persistent(span, verdicts):
            return False
        iso = self.isolate(span, verdicts)
        if iso.explained < c.min_explained:
            return False
        if c.evidence_needs_group and span.alarm == "window evidence" and (
                group_probability(iso.probabilities, self.voyage.vessel.groups) < c.decide_probability):
            return False  # weak evidence that no failure mode picks out: a disturbance, not a thruster's loss
        return not (c.gain_grid and c.isolation == "posterior" and _gain_explains(span, verdicts, self.run, iso))

    def lasting(self, span: EpisodeSpan, verdicts: WindowVerdicts, after: int | None = None) -> int | None:
        """First window after the episode's end (or after window `after`) from which `end_after` windows in a row
        fit the healthy model as well as the isolated failure (misfit ratio at least `back_ratio`) and, with
        `back_min_signature`, the failure would have shown in them (a thruster commanded near nothing, or a model
        that differs little from the healthy one, is no evidence that it is back); None while no such run is seen.
        An alarm that windows of any signature end within `min_duration_s` of its detection stays a passing
        disturbance (dropped by `final`): the signature, and `standing_back_ratio`, are asked of the end of an
        episode that stands."""
        c = self.config
        self.isolate(span, verdicts)  # first, as ever: the isolation kept for the span is the one judged here
        later = np.arange(span.last + 1 if after is None else after, len(verdicts.starts))
        if not len(later):
            return None
        J, pred = self._misfits_after(span, verdicts, later)
        anywhere = self._first_run(later, J[:, 1] >= c.back_ratio * J[:, 0])
        standing_ratio = max(c.back_ratio, c.standing_back_ratio)
        if anywhere is None or (c.back_min_signature <= 0 and standing_ratio == c.back_ratio):
            return anywhere
        end = int(verdicts.starts[anywhere]) if span.end_sample is None else max(span.end_sample,
                                                                                  int(verdicts.starts[anywhere]))
        if _over_within(span.detected_sample, end, self.dt, c.min_duration_s):
            return anywhere
        shows = (mode_signatures(pred, c.residual, self.voyage.vessel.length_pp_m)[:, 0] ** 2).mean(axis=1) >= (
            c.back_min_signature * self.cal.misfit0)
        return self._first_run(later, (J[:, 1] >= standing_ratio * J[:, 0]) & shows)

    def _misfits_after(self, span: EpisodeSpan, verdicts: WindowVerdicts, later: np.ndarray):
        """Mean square misfit (len(later), 2) of the healthy model and the isolated failure in the windows `later`,
        with the bias frozen at the episode's first window, and their predictions."""
        iso = self.isolate(span, verdicts)
        b = None if not self.config.bias else np.broadcast_to(verdicts.bias[span.first], (len(later), 3))
        pred, r = mode_residuals(self.cal.model, self.cal.drive, verdicts.starts[later], self.S,
                                 np.vstack([iso.reference(), iso.failure()]), b, self.config.residual,
                                 self.voyage.vessel.length_pp_m)
        return (r**2).mean(axis=2), pred

    def _first_run(self, later: np.ndarray, back: np.ndarray) -> int | None:
        """The first of `later` that begins `end_after` windows in a row where `back` holds, or None."""
        k = self.rule.end_after
        settled = np.convolve(back.astype(int), np.ones(k, dtype=int), "valid") == k
        hit = np.flatnonzero(settled)
        return int(later[hit[0]]) if len(hit) else None

    def unsettled(self, span: EpisodeSpan, verdicts: WindowVerdicts) -> int | None:
        """Where an episode that never fits the healthy model again ends all the same: the healthy model explains
        its windows as well as the isolated failure, judged from the first window after those isolation fitted."""
        return self.lasting(span, verdicts, _after_isolation_windows(span, self.S, self.step, self.config))

    def final(self, span: EpisodeSpan, verdicts: WindowVerdicts) -> bool:
        """An episode with its end known: long enough (or the vessel went off station during it), and still
        confirmed on the windows it now spans."""
        n = self.n
        went_off = self.off_station[verdicts.starts[span.first]: (n if span.end_sample is None
                                                                   else span.end_sample + 1)]
        if _over_within(span.detected_sample, span.end_sample, self.dt, self.config.min_duration_s) \
                and not went_off.any():
            self.isolate(span, verdicts)  # as it was confirmed: what the summary says of it
            if not self.too_short or self.too_short[-1].end_sample < span.detected_sample:  # the scan raises one
                self.too_short.append(span)  # again from the next window while the disturbance lasts: the first
            return False
        return not self.config.confirm_final or self.confirmed(span, verdicts)

    def with_later_failures(self, found: list[tuple[EpisodeSpan, Isolation]], v: WindowVerdicts):
        """The episodes with the later failures found while they last, in time order, each with the isolation
        reported for it (over more of its windows where the method says so)."""
        c = self.config
        if c.isolation == "posterior" and c.later_failures:
            for span, iso in list(found):
                found += _later_failures(span, iso, v, self.run, self.cal.threshold, self.rule,
                                         self.bias_with_failure)
        found.sort(key=lambda si: si[0].detected_sample)
        if c.isolation == "posterior" and c.episode_isolation_windows > c.isolation_windows:
            found = [(sp, _whole_isolation(sp, iso, found, v, self.run)) for sp, iso in found]
        return found

    def shorter_alarms(self, found: list[tuple[EpisodeSpan, Isolation]]) -> list[tuple[EpisodeSpan, Isolation]]:
        """The confirmed alarms over too soon, with their isolation, but none inside an episode."""
        return [(sp, self.isolations[sp]) for sp in self.too_short
                if not any(sp.detected_sample < (f.end_sample if f.end_sample is not None else np.inf)
                           and sp.end_sample > f.detected_sample for f, _ in found)]


def _window_lookahead(config: MethodConfig, dt: float) -> int:
    """Samples past its start before a window's alarm is known (detection.lookahead_s)."""
    return int(round(lookahead_s(config.init, config.bias) / dt))


GLR_QUIET_MEMORIES = 3.0  # after an episode, the sequential test counts onsets this many of its memories after the end


def _sequential_alarms(cal: Calibration, config: MethodConfig, dt: float) -> SequentialAlarms | None:
    """The samples where a sequential test of a loss rises over its limit, and the onset it found at each."""
    tests = [_test_alarms(name, loss, limit, c, dt) for name, loss, limit, c in cal.sequential_tests(config)]
    return SequentialAlarms.merged(tests) if tests else None


def _test_alarms(name: str, loss, limit: float, config: MethodConfig, dt: float) -> SequentialAlarms:
    at = loss.crossings(limit)
    ahead = SEQUENTIAL_LOOKAHEAD_S + config.glr_smooth_s / 2  # the centred fits see this far past a sample
    known = np.minimum(at + int(round(ahead / dt)), len(loss.statistic) - 1)
    quiet = np.full(len(at), int(round(GLR_QUIET_MEMORIES * config.glr_memory_s / dt)))
    return SequentialAlarms(known, loss.onset[at], quiet, (name,) * len(at))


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
    forces = run.drive.thruster_forces()  # one thruster's (n, 3) at a time
    per = np.stack([trailing_bias(forces[j], valid, starts, memory, least) for j in range(len(forces))],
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


def group_probability(p: np.ndarray, groups) -> float:
    """The probability of the most probable thruster's group: the sum over its members."""
    best = int(np.argmax(p))
    return float(sum(pi for pi, g in zip(p, groups, strict=True) if g == groups[best]))


def _episode(span: EpisodeSpan, iso: Isolation, config: MethodConfig, voyage: Voyage,
             verdicts_starts: np.ndarray) -> Episode:
    vessel = voyage.vessel
    names, groups = vessel.names, vessel.groups
    p = iso.probabilities
    best = int(np.argmax(p))
    group_p = group_probability(p, groups)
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

