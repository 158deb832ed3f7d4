"""Detection (paper eq. 5-7) over all windows of a voyage at once, and grouping of alarms into episodes."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..model.dynamics import Model, relative_wind, wind_load, wrap
from ..model.signals import smooth
from ..model.windows import Drive, mode_residuals, window_batches
from .methods import MethodConfig

SMOOTH_STATE_S = 10.0


@dataclass(frozen=True)
class Threshold:
    """delta = mu + k sigma (paper eq. 7) or, for the envelope, a limit per time into the window."""

    mu: float
    sigma: float
    k: float
    delta: float
    limit: np.ndarray  # (S,) residual limit at each sample of a window

    def ratio(self, r: np.ndarray, scale: np.ndarray | None = None) -> np.ndarray:
        """r / limit (B, S): above 1 is an exceedance; `scale` (B,) widens each window's limit."""
        return r / self.limit if scale is None else r / (self.limit * scale[:, None])


@dataclass(frozen=True)
class WindowVerdicts:
    """Per-window results of one detection pass: starts (sample index), residuals, exceedance."""

    starts: np.ndarray  # (B,)
    residual: np.ndarray  # (B, S)
    ratio_max: np.ndarray  # (B,)
    first_exceed: np.ndarray  # (B,) sample offset of the first exceedance, -1 if none
    bias: np.ndarray  # (B, 3)
    limit_scale: np.ndarray  # (B,) each window's limit is the threshold's times this (short_past_scale)

    @property
    def alarm(self) -> np.ndarray:
        return self.ratio_max > 1.0


ALARMS = {
    "window limit": "a window's residual crossed its limit",
    "window evidence": "windows above the reference in a row added up past the CUSUM limit",
    "sequential test": "the sequential test of a thruster's loss on the equation error crossed its limit",
    "slow sequential test": "the slow sequential test (the equation error low-passed, for seas) crossed its limit",
    "later failure": "a second failure's model stopped explaining the windows of an episode under way",
}


@dataclass(frozen=True)
class EpisodeSpan:
    """A run of alarming windows: indices into the window arrays; `end` is exclusive, None while ongoing."""

    first: int
    last: int
    detected_sample: int
    end_sample: int | None
    rise: int | None = None  # first window of the run above the reference that ends in the alarm
    earliest: int | None = None  # window whose start bounds the onset from below (a window length before `rise`)
    alarm: str = "window limit"  # what raised it: one of ALARMS


def make_drive(t, eta, nu, thrust, wind_ne, T, dt, init: str, columns: np.ndarray | None = None) -> Drive:
    """Inputs of the window batch; the initial state is measured (paper) or Savitzky-Golay smoothed."""
    if init == "smoothed":
        eta0 = smooth(eta, dt, SMOOTH_STATE_S)
        eta0[:, 2] = wrap(smooth(eta[:, 2], dt, SMOOTH_STATE_S, angle=True))
        nu0 = smooth(nu, dt, SMOOTH_STATE_S)
    else:
        eta0, nu0 = eta, nu
    return Drive(np.column_stack([eta0, nu0]), eta, np.nan_to_num(thrust), np.nan_to_num(wind_ne), T, dt,
                 None if columns is None else np.nan_to_num(columns))


EQUATION_SMOOTH_S = 20.0  # the equation error's velocities and accelerations are Savitzky-Golay over this span


def lookahead_s(init: str, bias: bool) -> float:
    """How far past a window's start its verdict sees: the smoothed initial state, and the equation error the bias
    learns from up to the start, are centred fits over SMOOTH_STATE_S and EQUATION_SMOOTH_S. A window's alarm is
    known no sooner than its start plus this, as a log read live would have it."""
    return max(SMOOTH_STATE_S / 2 if init == "smoothed" else 0.0, EQUATION_SMOOTH_S / 2 if bias else 0.0)


SEQUENTIAL_LOOKAHEAD_S = EQUATION_SMOOTH_S / 2  # the sequential test's statistic at t sees the equation error's
# centred fit to t + this: its alarm is known from then on


def smoothed_relative_wind(drive: Drive) -> tuple[np.ndarray, np.ndarray]:
    """Relative wind speed (m/s) and angle (rad) per sample on the smoothed velocities the equation error uses."""
    nu_s = smooth(drive.x0[:, 3:], drive.dt, EQUATION_SMOOTH_S)
    return relative_wind(drive.x0[:, 2], nu_s[:, 0], nu_s[:, 1], drive.wind_ne[:, 0], drive.wind_ne[:, 1])


def equation_wind_load(model: Model, drive: Drive) -> np.ndarray:
    """tau_wind per sample (n, 3) as the equation error takes it."""
    return wind_load(model.wind_scale, model.wind_curve, *smoothed_relative_wind(drive))


def equation_error(model: Model, drive: Drive, tau_w: np.ndarray | None = None) -> np.ndarray:
    """Body force the healthy model cannot explain, per sample (N, N, N m): M nu' + D nu - T u - tau_w (less the
    drive's wave drift where it has one);
    `tau_w` where the caller has it already (equation_wind_load). Within half the smoothing span of the log's
    first and last sample, where Savitzky-Golay extrapolates the accelerations (a few MN on a big hull), it holds
    the value a half span in: the bias and the sequential test would otherwise take that ramp for a force."""
    nu = drive.x0[:, 3:]
    nu_s = smooth(nu, drive.dt, EQUATION_SMOOTH_S)
    nu_dot = smooth(nu, drive.dt, EQUATION_SMOOTH_S, deriv=1)
    tau_w = equation_wind_load(model, drive) if tau_w is None else tau_w
    err = nu_dot @ model.M.T + nu_s @ model.D.T - drive.force() - tau_w
    if drive.drift is not None:
        err -= drive.drift
    inside = equation_interior(len(err), drive.dt)
    if inside.any():
        first, last = np.flatnonzero(inside)[[0, -1]]
        err[:first], err[last + 1:] = err[first], err[last]
    return err


def equation_interior(n: int, dt: float, extra_s: float = 0.0) -> np.ndarray:
    """(n,) the samples at least half the equation error's smoothing span (and half of an `extra_s` smoothing of
    it) from either end of the log (all of them in a log too short to have any)."""
    half = int(round((EQUATION_SMOOTH_S + extra_s) / 2 / dt))
    inside = np.zeros(n, dtype=bool)
    inside[half: n - half] = True
    return inside if inside.any() else ~inside


def trailing_bias(err: np.ndarray, usable: np.ndarray, starts: np.ndarray, memory: int,
                  least: int | None = None) -> np.ndarray:
    """Mean of `err` over the `memory` most recent usable samples before each start s (B, 3). Unusable
    samples (gaps, episodes) are skipped, so during an episode the bias stays what it was before it;
    windows near the start of the log, with fewer than `least` usable samples before them (default `memory`),
    use the log's first `least` usable samples."""
    e = np.where(usable[:, None], np.nan_to_num(err), 0.0)
    c = np.concatenate([np.zeros((1, 3)), np.cumsum(e, axis=0)])
    n = np.concatenate([[0], np.cumsum(usable)])
    total = int(n[-1])
    if total == 0:
        return np.zeros((len(starts), 3))
    have = n[starts]
    want_lo = np.maximum(have - memory, 0)
    want_hi = np.maximum(have, np.minimum(memory if least is None else least, total))
    lo = np.searchsorted(n, want_lo, side="left")
    hi = np.searchsorted(n, want_hi, side="left")
    cnt = n[hi] - n[lo]
    return np.where(cnt[:, None] > 0, (c[hi] - c[lo]) / np.maximum(cnt, 1)[:, None], 0.0)


def window_residuals(model: Model, drive: Drive, starts: np.ndarray, length: int, config: MethodConfig,
                     length_m: float, bias: np.ndarray | None) -> np.ndarray:
    """Healthy-model residual r (B, S) of every window, worked out a batch of windows at a time (each window is
    integrated on its own), so that only (B, S) is kept of a whole log's windows, not their predicted poses."""
    healthy = np.ones((1, drive.thrust.shape[1]))
    out = np.empty((len(starts), length))
    for sl in window_batches(len(starts), length):
        out[sl] = mode_residuals(model, drive, starts[sl], length, healthy, None if bias is None else bias[sl],
                                 config.residual, length_m)[1][:, 0]
    return out


def calibrate(r_cal: np.ndarray, config: MethodConfig) -> Threshold:
    """Threshold from fault-free window residuals (B, S)."""
    mu, sigma = float(np.mean(r_cal)), float(np.std(r_cal))
    S = r_cal.shape[1]
    if config.threshold == "mu_k_sigma":
        delta = mu + config.k * sigma
        return Threshold(mu, sigma, config.k, delta, np.full(S, delta))
    if config.envelope_median_ratio > 0:  # robust to failure windows among them: a multiple of the median
        q = config.envelope_median_ratio * np.median(r_cal, axis=0)
    else:
        q = np.quantile(r_cal, config.envelope_quantile, axis=0)
    limit = config.envelope_margin * np.maximum.accumulate(q) + config.envelope_floor_m
    delta = float(limit[-1])
    return Threshold(mu, sigma, (delta - mu) / sigma if sigma > 0 else 0.0, delta, limit)


def short_past_scale(valid: np.ndarray, starts: np.ndarray, memory: int, margin: float) -> np.ndarray:
    """Limit scale per window (B,): 1 + margin (1 - past / memory) for a window with fewer than `memory` usable
    samples before it, 1 otherwise. A bias learnt from a short past is less certain than the bias of the windows
    the threshold was mostly set on; without this, the first minutes of a log raise false alarms."""
    past = np.concatenate([[0], np.cumsum(valid)])[starts]
    return 1.0 + margin * (1.0 - np.minimum(past, memory) / max(memory, 1))


def verdicts(r: np.ndarray, threshold: Threshold, starts: np.ndarray, bias: np.ndarray,
             scale: np.ndarray | None = None) -> WindowVerdicts:
    """Each window's peak ratio to its limit and first exceedance."""
    scale = np.ones(len(starts)) if scale is None else scale
    ratio = threshold.ratio(r, scale)
    over = ratio > 1.0
    first = np.where(over.any(axis=1), over.argmax(axis=1), -1)
    return WindowVerdicts(starts, r, ratio.max(axis=1), first, bias, scale)


NO_END = -(2**62)  # no episode has ended yet


@dataclass(frozen=True)
class SequentialAlarms:
    """The sequential tests' alarms for `detect_episodes`: the samples where one crossed its limit (sorted), the onset
    it found at each and its `quiet` (samples): after an episode ends, only onsets this long after the end count. The
    test's drift estimate has learnt the episode's loss by then, so the thruster's return looks to it like the loss
    of one that pushes the other way until its memory has passed."""

    at: np.ndarray
    onset: np.ndarray
    quiet: np.ndarray
    test: tuple[str, ...] = ()  # the test that raised each alarm (one of ALARMS); () for "sequential test" all

    def next(self, sample: int, last_end: int) -> int | None:
        """Index of the first alarm at or after `sample` whose onset is its quiet after `last_end` (the last
        episode's end) or later, or None."""
        i = int(np.searchsorted(self.at, sample))
        ok = np.flatnonzero(self.onset[i:] >= last_end + self.quiet[i:])
        return i + int(ok[0]) if len(ok) else None

    @staticmethod
    def merged(tests: list[SequentialAlarms]) -> SequentialAlarms:
        """Several tests' alarms as one, in the order they are known."""
        at = np.concatenate([t.at for t in tests])
        order = np.argsort(at, kind="stable")
        names = [n for t in tests for n in (t.test or ("sequential test",) * len(t.at))]
        return SequentialAlarms(at[order], np.concatenate([t.onset for t in tests])[order],
                                np.concatenate([t.quiet for t in tests])[order], tuple(names[k] for k in order))

    def name(self, i: int) -> str:
        """What raised alarm i (ALARMS)."""
        return self.test[i] if self.test else "sequential test"


def _first_clean_run(alarm: np.ndarray, slot: np.ndarray, end_after: int) -> int | None:
    """Index of the first window that begins `end_after` clean slots in a row, or None. Windows sit on a
    grid of slots; a slot without a window (a gap in the data) counts as clean."""
    slot = slot - slot[0]
    on_grid = np.zeros(int(slot[-1]) + 1 + end_after, dtype=int)
    on_grid[slot[alarm]] = 1
    c = np.concatenate([[0], np.cumsum(on_grid)])
    clean_run = (c[end_after:] - c[:-end_after]) == 0  # slots k..k+end_after-1 all clean
    ok = np.flatnonzero(~alarm & clean_run[slot])
    if not len(ok):
        return None
    i = int(ok[0])
    return i if slot[i] + end_after - 1 <= slot[-1] else None


def _earliest(starts: np.ndarray, rise: int, pos: int, length: int) -> int:
    """The window a window length before `rise` (not before `pos`): the failure began no earlier than its start."""
    return max(pos, min(int(np.searchsorted(starts, starts[rise] - (length - 1), side="left")), rise))


def cusum(x: np.ndarray) -> np.ndarray:
    """One-sided CUSUM g_k = max(0, g_{k-1} + x_k), g_0 = 0, in closed form (Lindley): S_k - min(0, min S_j)."""
    S = np.cumsum(x)
    return S - np.minimum(np.minimum.accumulate(S), 0.0)


@dataclass(frozen=True)
class AlarmRule:
    """A window alarms when its residual crosses the limit (ratio > 1), or when the evidence of windows in a
    row above `reference` (ratio units) accumulates past `cusum_limit`; an episode ends after `end_after`
    windows in a row at or below `reference`."""

    reference: float = 0.7
    cusum_limit: float = 0.3
    end_after: int = 3


def first_alarm(ratio: np.ndarray, rule: AlarmRule) -> tuple[int, bool] | None:
    """First window that raises an alarm, and whether it was the residual crossing its limit."""
    g = cusum(ratio - rule.reference)
    hit = np.flatnonzero((ratio > 1.0) | (g > rule.cusum_limit))
    if not len(hit):
        return None
    k = int(hit[0])
    return k, bool(ratio[k] > 1.0)


def detect_episodes(residual_fn, starts: np.ndarray, threshold: Threshold, step: int, length: int,
                    rule: AlarmRule, bias_fn=None, confirm=None, lasting=None, limit_scale=None,
                    unsettled=None, restart_scale=None, final=None,
                    sequential=None, lookahead: int = 0) -> tuple[WindowVerdicts, list[EpisodeSpan]]:
    """Windows judged in order, one episode at a time: the bias (if any) learns only from samples outside
    episodes and is frozen at its value when an episode starts; the episode ends when `rule.end_after`
    windows in a row fit the healthy model again. Vectorised over windows; the loop is over episodes.

    `residual_fn(starts, bias)` returns residuals (B, S); `bias_fn(starts, excluded)` returns (B, 3) biases
    learnt outside the excluded sample mask, or is None for a method without bias. `confirm(span, verdicts)`,
    if given, may reject a candidate (for example one that no thruster failure explains); the scan then goes on
    from the window after the candidate's first as if it had not been raised. `lasting(span, verdicts)`, if given,
    returns the index of the window from which the failure is no longer evident (None: it lasts to the end), so that
    an episode whose motion has settled does not end while its thruster is still down. `limit_scale` (B,) widens
    each window's limit (short_past_scale). `unsettled(span, verdicts)`, if given, is asked where an episode whose
    windows never fit the healthy model again ends all the same (None: it lasts to the end). After such an end the
    bias its windows were judged with is stale: it restarts from the samples after the end
    (`bias_fn(starts, excluded, True)`), and the limit of the windows after it is `restart_scale(starts, excluded)`
    (a short past's wider limit) where given. `final(span, verdicts)`, if given, may still reject an episode once its
    end is known, as `confirm` does. `sequential` (SequentialAlarms), if given, is a second test's alarms: where one
    comes before the windows' next alarm, the episode starts there instead. A window's alarm is known no sooner than
    `lookahead` samples after its start (`lookahead_s`); the sequential test's alarms come with theirs applied.
    """
    B = len(starts)
    scan = _Scan.opening(residual_fn, starts, threshold, length, bias_fn, limit_scale)
    slot = starts // step
    spans: list[EpisodeSpan] = []
    pos = 0
    last_end = NO_END  # the last episode's end: the sequential tests' alarms count from their quiet after it
    while pos < B:
        found = _next_alarm(scan, pos, rule, threshold, length, lookahead, sequential, last_end)
        if found is None:
            break
        a, rise, detected, alarm = found
        earliest = _earliest(starts, rise, pos, length)
        before = scan.saved(a) if confirm or final else None
        if bias_fn:  # from the episode's first window on, the bias frozen where the failure may have begun
            frozen = np.broadcast_to(scan.bias[earliest], (B - a, 3)).copy()
            e, busy_idx, judged = _healthy_again_judged(scan, a, frozen, slot, rule, residual_fn, threshold)
        else:
            (e, busy_idx), judged = _healthy_again(scan, a, slot, rule), B
        span = EpisodeSpan(a, int(busy_idx[-1]), detected, _end_sample(starts, e, detected), rise, earliest, alarm)
        if confirm is not None and not confirm(span, scan.verdicts()):
            scan.restore(a, before)
            pos = a + 1  # fresh evidence from the next window: a failure may begin inside a rejected disturbance
            continue
        if e is not None and lasting is not None:
            e, span = _lasting_end(scan, span, e, lasting)
        if judged < (B if e is None else e):  # the episode's windows all judged with its frozen bias
            scan.judge(judged, frozen[judged - a:], residual_fn, threshold, B if e is None else e)
        restart = False
        if e is None and unsettled is not None:
            e, span = _unsettled_end(scan, span, busy_idx, unsettled)
            restart = e is not None
        if sequential is not None and span.end_sample is not None:  # kept or dropped, the test has learnt it
            last_end = max(last_end, span.end_sample)
        if final is not None and not final(span, scan.verdicts()):
            scan.restore(a, before)
            pos = a + 1
            continue
        spans.append(span)
        if e is None:
            break
        if bias_fn:
            _learn_again_after(scan, span, e, restart, residual_fn, threshold, bias_fn, restart_scale)
        pos = e
    return scan.verdicts(), spans


@dataclass
class _Scan:
    """The windows' verdicts as the scan over them has them: from an episode's first window on they are judged
    again with the bias frozen there, and after its end with a bias learnt without the episode's samples."""

    starts: np.ndarray
    ratio: np.ndarray
    first: np.ndarray
    r: np.ndarray
    bias: np.ndarray
    scale: np.ndarray
    excluded: np.ndarray  # samples the bias learns nothing from (the episodes found)

    @classmethod
    def opening(cls, residual_fn, starts: np.ndarray, threshold: Threshold, length: int, bias_fn,
                limit_scale: np.ndarray | None) -> _Scan:
        """Every window judged with the bias learnt from the whole past (no episode known yet)."""
        B = len(starts)
        scale = np.ones(B) if limit_scale is None else limit_scale
        excluded = np.zeros(int(starts[-1]) + length + 1 if B else 0, dtype=bool)
        bias = bias_fn(starts, excluded) if bias_fn else np.zeros((B, 3))
        v = verdicts(residual_fn(starts, bias if bias_fn else None), threshold, starts, bias, scale)
        return cls(starts, v.ratio_max.copy(), v.first_exceed.copy(), v.residual.copy(), bias, scale, excluded)

    def verdicts(self) -> WindowVerdicts:
        return WindowVerdicts(self.starts, self.r, self.ratio, self.first, self.bias, self.scale)

    def saved(self, a: int) -> tuple[np.ndarray, ...]:
        return self.ratio[a:].copy(), self.first[a:].copy(), self.r[a:].copy(), self.bias[a:].copy()

    def restore(self, a: int, saved: tuple[np.ndarray, ...]) -> None:
        self.ratio[a:], self.first[a:], self.r[a:], self.bias[a:] = saved

    def judge(self, at: int, bias: np.ndarray, residual_fn, threshold: Threshold, upto: int | None = None) -> None:
        """The windows from `at` (to `upto`, else the last) judged again with `bias` (one row per window from `at`;
        rows past `upto` unused)."""
        w = slice(at, upto)
        starts = self.starts[w]
        bias = bias[: len(starts)]
        v = verdicts(residual_fn(starts, bias), threshold, starts, bias, self.scale[w])
        self.ratio[w], self.first[w], self.r[w], self.bias[w] = v.ratio_max, v.first_exceed, v.residual, bias


def _window_alarm(scan: _Scan, pos: int, rule: AlarmRule, threshold: Threshold, length: int,
                  lookahead: int) -> tuple[int, int, int, str] | None:
    """The windows' next alarm from window `pos`: (its window, the rise, the sample it is known at, what raised
    it), or None."""
    starts = scan.starts
    onset = first_alarm(scan.ratio[pos:], rule)
    if onset is None:
        return None
    a = pos + onset[0]
    # The rise: the windows before the alarm already above the reference. The failure acted in the first of them,
    # and began no earlier than a window length before it; the bias is frozen at its value there, so the part of
    # the failure it learnt while the evidence gathered does not hide the failure afterwards.
    quiet = np.flatnonzero(scan.ratio[pos:a] <= rule.reference)
    rise = pos + int(quiet[-1]) + 1 if len(quiet) else pos
    # The time the evidence was in: the first exceedance, or, for accumulated evidence, when the last of the
    # windows that added to it had reached its peak (a window's peak ratio is known from that sample on).
    if onset[1]:
        # a later window of those overlapping this one may cross sooner (it starts nearer the failure)
        near = np.arange(a, int(np.searchsorted(starts, starts[a] + length - 1, side="right")))
        crossed = near[scan.first[near] >= 0]
        return a, rise, int(np.min(starts[crossed] + np.maximum(scan.first[crossed], lookahead))), "window limit"
    lo = _earliest(starts, rise, pos, length)
    peaks = np.argmax(threshold.ratio(scan.r[lo: a + 1], scan.scale[lo: a + 1]), axis=1)
    return a, rise, int(np.max(starts[lo: a + 1] + np.maximum(peaks, lookahead))), "window evidence"


def _next_alarm(scan: _Scan, pos: int, rule: AlarmRule, threshold: Threshold, length: int, lookahead: int,
                sequential: SequentialAlarms | None, last_end: int) -> tuple[int, int, int, str] | None:
    """The next alarm from window `pos`, the windows' or the sequential test's, whichever is known sooner; the
    test's episode starts at the window on or before the onset it found."""
    found = _window_alarm(scan, pos, rule, threshold, length, lookahead)
    if sequential is not None:
        i = sequential.next(int(scan.starts[pos]), last_end)
        if i is not None and (found is None or sequential.at[i] < found[2]):
            a = int(np.clip(np.searchsorted(scan.starts, sequential.onset[i], side="right") - 1, pos,
                            len(scan.starts) - 1))
            found = a, a, int(sequential.at[i]), sequential.name(i)
    return found


def _healthy_again(scan: _Scan, a: int, slot: np.ndarray, rule: AlarmRule,
                   upto: int | None = None) -> tuple[int | None, np.ndarray]:
    """The window from which `rule.end_after` windows in a row fit the healthy model again (None: never, or not
    before window `upto`), and the windows from `a` before it that are above the reference (`a` always among
    them)."""
    busy = scan.ratio[a:upto] > rule.reference
    busy[0] = True
    rel = _first_clean_run(busy, slot[a:upto], rule.end_after)
    e = None if rel is None else a + rel
    return e, np.flatnonzero(busy[: len(busy) if e is None else e - a]) + a


FIRST_JUDGED = 64  # windows a candidate's frozen bias is first judged over; doubled until its end is among them


def _healthy_again_judged(scan: _Scan, a: int, frozen: np.ndarray, slot: np.ndarray, rule: AlarmRule, residual_fn,
                          threshold: Threshold) -> tuple[int | None, np.ndarray, int]:
    """`_healthy_again` for a candidate whose windows from `a` are judged with its `frozen` bias (B - a, 3): every
    one of them takes the bias at once, but their residuals only as far as the search for the end reaches, so a
    rejected candidate (most of them, in rough seas) costs its own span and not the rest of the log. Returns the
    end, the busy windows, and the window up to which the frozen bias's verdicts stand."""
    B = len(scan.starts)
    scan.bias[a:] = frozen
    judged, k = a, FIRST_JUDGED
    while True:
        hi = min(B, a + k)
        scan.judge(judged, frozen[judged - a: hi - a], residual_fn, threshold, hi)
        judged = hi
        e, busy_idx = _healthy_again(scan, a, slot, rule, hi)
        if e is not None or hi == B:
            return e, busy_idx, judged
        k *= 2


def _end_sample(starts: np.ndarray, e: int | None, detected: int) -> int | None:
    return None if e is None else max(int(starts[e]), detected)


def _lasting_end(scan: _Scan, span: EpisodeSpan, e: int, lasting) -> tuple[int | None, EpisodeSpan]:
    """The end where the motion settled moved to where the thruster is back: the DP controller may have made up for
    a thruster still down, so the episode lasts until the healthy model explains the windows as well as the
    isolated failure does (None: to the log's end)."""
    back = lasting(span, scan.verdicts())
    e = None if back is None else max(e, back)
    last = span.last if e is None else max(span.last, e - 1)
    last = last if e is not None else max(last, len(scan.starts) - 1)
    return e, replace(span, last=last, end_sample=_end_sample(scan.starts, e, span.detected_sample))


def _unsettled_end(scan: _Scan, span: EpisodeSpan, busy_idx: np.ndarray, unsettled) -> tuple[int | None, EpisodeSpan]:
    """Where an episode whose windows never fit the healthy model again ends all the same (None: it does not)."""
    e = unsettled(span, scan.verdicts())
    if e is None:
        return None, span
    before_end = busy_idx[busy_idx < e]
    return e, replace(span, last=int(before_end[-1]) if len(before_end) else span.first,
                      end_sample=_end_sample(scan.starts, e, span.detected_sample))


def _learn_again_after(scan: _Scan, span: EpisodeSpan, e: int, restart: bool, residual_fn, threshold: Threshold,
                       bias_fn, restart_scale) -> None:
    """After an episode, the windows from `e` judged with a bias learnt without its samples; after an unsettled end
    (`restart`) the bias it was judged with is stale, so it restarts from the samples after the end, and the limit
    of the windows after it is `restart_scale`'s (a short past's wider one) where given."""
    starts = scan.starts
    scan.excluded[0 if restart else int(starts[span.first]): span.end_sample] = True
    if restart and restart_scale is not None:
        scan.scale = scan.scale.copy()
        scan.scale[e:] = restart_scale(starts[e:], scan.excluded)
    nb = bias_fn(starts[e:], scan.excluded, True) if restart else bias_fn(starts[e:], scan.excluded)
    scan.judge(e, nb, residual_fn, threshold)
