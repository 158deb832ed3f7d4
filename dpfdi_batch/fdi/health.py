"""Thruster health over a voyage: each thruster's effectiveness, its uncertainty and the load it carried.

What one log can tell (measured in benchmarks/health/identifiability.py): a change of a thruster's
effectiveness within the log, against the log's own calibration. A thruster already degraded when the log
starts cannot be told from wind coefficients and current in steady DP: the wind fit and the bias absorb its
missing force, and closed-loop regressions of the force balance come out biased low for every thruster. So
the effectiveness here is relative to the calibration: 1 outside episodes, each episode's estimate inside it
(weighted by the probability that the thruster is the one), averaged over the log's time. Outside episodes the
uncertainty is the loss detection could have missed: half of `detectable_loss`, the share of a thruster's
command whose loss brings the residual of a typical window to the alarm limit or, where the method runs the
sequential test of a loss, the test's statistic to its limit within its horizon, whichever is smaller.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.windows import mode_signatures, predict, valid_starts
from .isolation import total_loss_modes

MAX_WINDOWS = 240  # windows the detectable loss is measured on, spread over the log
ESTIMATE_STDERR = 0.05  # an episode's effectiveness to within half a step of the isolation grid
BASIS = ("relative to the log's own calibration: a thruster delivers 100 % of its command outside episodes and "
         "each episode's estimate inside it, averaged over the log; a thruster already degraded when the log starts "
         "reads as healthy (it cannot be told from the wind and current in steady DP)")


@dataclass(frozen=True)
class ThrusterHealth:
    """Per thruster (N,): mean effectiveness over the log, its standard error, mean |command| / rating, the
    smallest loss of command detection would have seen at a typical time (1: not even a total loss)."""

    names: tuple[str, ...]
    effectiveness: np.ndarray
    stderr: np.ndarray
    load: np.ndarray
    detectable_loss: np.ndarray
    timeline: np.ndarray  # (n, N) expected effectiveness at each sample
    hourly: np.ndarray  # (H, N) mean over each hour of the log from its start (NaN for an hour not judged)

    def as_dict(self) -> dict[str, dict]:
        """The summary's `thruster_health` (contract 1.1) with this tool's extra keys."""
        return {nm: {"effectiveness": round(float(self.effectiveness[i]), 4), "stderr": round(float(self.stderr[i]), 4),
                     "load": round(float(self.load[i]), 4), "detectable_loss": round(float(self.detectable_loss[i]), 4),
                     "hourly_effectiveness": [round(float(x), 4) if np.isfinite(x) else None
                                              for x in self.hourly[:, i]]}
                for i, nm in enumerate(self.names)}


def thruster_health(analysis) -> ThrusterHealth:
    """Health of every thruster from an Analysis (its episodes, model, drive and threshold)."""
    voyage = analysis.voyage
    vessel = voyage.vessel
    n, N = voyage.frame.height, len(vessel.names)
    detectable = detectable_loss(analysis)
    mean, var = episode_timeline(analysis, n, N)
    usable = voyage.valid
    if analysis.detect_between is not None:  # a time window: its health, not the calibration margin's
        lo, hi = analysis.detect_between
        usable = usable & (voyage.t_s >= lo) & (voyage.t_s <= hi)
    w = usable if usable.any() else np.ones(n, dtype=bool)
    eff = mean[w].mean(axis=0)
    outside = ~np.any(var[w] > 0, axis=1)  # samples no episode covers
    share_outside = float(outside.mean())
    ref_var = (0.5 * detectable) ** 2
    stderr = np.sqrt(var[w].mean(axis=0) + share_outside * ref_var)
    load = np.nanmean(np.abs(voyage.thrust[w]), axis=0) / vessel.max_thrust_n
    hour = (voyage.t_s // 3600.0).astype(int)  # hours of the log from its start (t_s counts from there)
    sums = np.zeros((int(hour.max()) + 1, N))
    np.add.at(sums, hour[w], mean[w])
    counts = np.bincount(hour[w], minlength=len(sums))[:, None]
    hourly = np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)
    return ThrusterHealth(vessel.names, eff, stderr, np.nan_to_num(load), detectable, mean, hourly)


def episode_timeline(analysis, n: int, N: int) -> tuple[np.ndarray, np.ndarray]:
    """Expected effectiveness (n, N) and its variance per sample: from each episode's onset (its detection where
    no onset was estimated) to its end, under the isolation's probabilities; a later episode, whose modes start
    from an earlier failure, overrides that one where they overlap."""
    t = analysis.voyage.t_s
    mean, var = np.ones((n, N)), np.zeros((n, N))
    for ep in sorted(analysis.episodes, key=lambda e: e.detected_at_s):
        iso = ep.isolation
        base = np.ones(N) if iso.base is None else np.asarray(iso.base, dtype=float)
        est = np.where(np.isfinite(iso.effectiveness), iso.effectiveness, 0.0)
        p = np.asarray(iso.probabilities, dtype=float)
        m = p * est + (1.0 - p) * base
        v = p * (1.0 - p) * (est - base) ** 2 + p * ESTIMATE_STDERR**2
        lo, hi = episode_samples(t, ep)
        mean[lo:hi], var[lo:hi] = m, v
    return mean, var


def episode_samples(t: np.ndarray, ep) -> tuple[int, int]:
    """The samples [lo, hi) an episode covers: from its onset (its detection where no onset was estimated) to its
    end (the log's end while it lasts)."""
    start = ep.detected_at_s if ep.onset_s is None else ep.onset_s
    lo = int(np.searchsorted(t, start, side="left"))
    return lo, len(t) if ep.ended_at_s is None else int(np.searchsorted(t, ep.ended_at_s, side="left"))


def detectable_loss(analysis) -> np.ndarray:
    """Per thruster (N,): the smallest loss of command that the windows or, where they run, the sequential tests
    would have raised an alarm for at a typical time of the log (`window_detectable_loss`,
    glr.LossEvidence.detectable_share), the smallest of them."""
    loss = window_detectable_loss(analysis)
    cal = analysis.calibration
    if cal is None:
        return loss
    for _name, ev, limit, _config in cal.sequential_tests(analysis.method):
        loss = np.minimum(loss, ev.detectable_share(limit, analysis.voyage.valid))
    return loss


def window_detectable_loss(analysis) -> np.ndarray:
    """Per thruster (N,): median over windows spread across the log of 1 / (peak of a total loss's signature
    against the alarm limit), clipped to [0, 1]. The signature is the residual between the model with that
    thruster dead and the healthy model, both from the window's measured start: what the failure alone adds."""
    voyage, S = analysis.voyage, analysis.window_samples
    N = len(voyage.vessel.names)
    starts = valid_starts(voyage.valid, S, S - 1)
    if not len(starts):
        return np.ones(N)
    starts = starts[np.unique(np.linspace(0, len(starts) - 1, min(MAX_WINDOWS, len(starts))).astype(int))]
    modes = total_loss_modes(N)
    pred = predict(analysis.model, analysis.drive, starts, S, modes)  # (B, 1 + N, S, 3)
    sig = mode_signatures(pred, analysis.method.residual, voyage.vessel.length_pp_m)  # (B, N, S)
    peak = (sig / analysis.threshold.limit).max(axis=2)
    with np.errstate(divide="ignore"):
        loss = np.median(1.0 / np.maximum(peak, 1e-9), axis=0)
    return np.clip(loss, 0.0, 1.0)
