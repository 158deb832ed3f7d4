"""Per-sample evidence for people and for Foxglove: the healthy model's prediction and residual against the
limit, over windows that follow each other (as the paper draws them)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.windows import mode_residuals
from .analysis import Analysis


@dataclass(frozen=True)
class Evidence:
    """Series on the voyage grid; NaN where no window covers a sample."""

    t_s: np.ndarray
    residual: np.ndarray  # r of the window the sample belongs to
    limit: np.ndarray  # threshold at that time into the window
    predicted: np.ndarray  # (n, 3) healthy-model pose
    window_start_s: np.ndarray


def evidence(analysis: Analysis) -> Evidence:
    """Tile the log with consecutive windows (every (S-1)/step-th detection window) and predict each."""
    v, S, step = analysis.verdicts, analysis.window_samples, analysis.window_step
    per = -(-(S - 1) // step)  # windows on slots that are multiples of `per` do not overlap
    idx = np.flatnonzero((v.starts // step) % per == 0)
    starts = v.starts[idx]
    n = analysis.voyage.frame.height
    n_thr = analysis.drive.thrust.shape[1]
    pred, r = mode_residuals(analysis.model, analysis.drive, starts, S, np.ones((1, n_thr)),
                             v.bias[idx] if analysis.method.bias else None, analysis.method.residual,
                             analysis.voyage.vessel.length_pp_m)
    pred, r = pred[:, 0], r[:, 0]
    out_r, out_l = np.full(n, np.nan), np.full(n, np.nan)
    out_p, out_w = np.full((n, 3), np.nan), np.full(n, np.nan)
    pos = starts[:, None] + np.arange(S - 1)
    out_r[pos] = r[:, :-1]
    out_l[pos] = analysis.threshold.limit[None, :-1] * v.limit_scale[idx, None]
    out_p[pos] = pred[:, :-1]
    out_w[pos] = analysis.voyage.t_s[starts][:, None]
    return Evidence(analysis.voyage.t_s, out_r, out_l, out_p, out_w)
