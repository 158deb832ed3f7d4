"""Slow wave drift learnt from the log's own wave-frequency motion.

A hull's second-order drift goes with the square of the envelope of the wave groups (Newman), and its first-order
motion follows the same waves. So the recent mean square of the body velocities' wave-frequency parts (now and a
little earlier, for the hull's lag) is a regressor of the slowly varying force the healthy model cannot explain.
Its coefficients are fitted by least squares on the fit part of the calibration span, with the slow part of the
equation error as the target. An axis keeps them only where they predict the held-back part (R^2 at least
`min_r2`); every other axis gets no drift model. The force is mean-free over the fit, so the bias (current, the
mean drift) keeps its own.

Everything here is causal but the wave-frequency split, a centred mean over `WAVE_S`, whose half span is no more than
the equation error's own lookahead (detection.EQUATION_SMOOTH_S / 2). The regressors are (n, 36) floats: a
week-long log on the usual 2 Hz grid would need about 350 MB of them beside the analysis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .signals import moving_average, trailing_mean

WAVE_S = 20.0  # periods shorter than this are wave frequency
ENVELOPE_S = 20.0  # the wave motion's mean square: a trailing mean over this span (two wave periods or so)
SLOW_S = 30.0  # the drift the fit explains: the equation error's mean over this span
LAGS_S = (0.0, 10.0, 20.0, 30.0, 45.0, 60.0)  # the regressors as they were this long ago: the drift and the
# equation error's view of it follow the groups by up to a minute (2026-12-25, on the outside tuning seeds: 60 s means
# and lags of 0 to 40 s left the drift's peaks tens of seconds out of step, which the fast sequential test took for
# losses)
FORMED_S = WAVE_S / 2 + ENVELOPE_S + max(LAGS_S)  # the regressors hold the log's first values before this
PAIRS = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))  # u^2, v^2, r^2, u v, u r, v r
RIDGE = 1e-3  # of each scaled regressor's own sum of squares: collinear lags stay bounded


@dataclass(frozen=True)
class WaveDrift:
    """The fitted drift model: force = (X - mean) @ coef per axis, on the regressors `envelope_regressors` makes."""

    coef: np.ndarray  # (k, 3), zero on the axes that did not predict the held-back part
    mean: np.ndarray  # (k,) the regressors' mean over the fit
    r2: np.ndarray  # (3,) held-back R^2 per axis (surge, sway, yaw), nan where it could not be scored
    used: np.ndarray  # (3,) bool: the axes that keep their coefficients

    def force(self, X: np.ndarray, dt: float) -> np.ndarray:
        """(n, 3) body force (N, N, N m) of the drift model on regressors X (n, k). Over the log's first
        `FORMED_S`, before the regressors have the wave motion they average, it holds its first formed value: a
        drift model switched on mid-log would be a step in the force, what a loss looks like."""
        out = (X - self.mean) @ self.coef
        k = min(len(out) - 1, int(round(FORMED_S / dt)))
        if k > 0:
            out[:k] = out[k]
        return out


def envelope_regressors(nu: np.ndarray, dt: float, lags_s: tuple[float, ...] = LAGS_S) -> np.ndarray:
    """(n, 6 x lags) the trailing means over ENVELOPE_S of the products of the body velocities' wave-frequency parts,
    each as it was `lags_s` ago (held at the log's first value before it)."""
    nu = np.nan_to_num(np.asarray(nu, dtype=float))
    wave = nu - moving_average(nu, max(1, int(round(WAVE_S / dt))))
    prod = np.column_stack([wave[:, a] * wave[:, b] for a, b in PAIRS])
    slow = trailing_mean(prod, max(1, int(round(ENVELOPE_S / dt))))
    cols = []
    for lag in lags_s:
        k = min(len(slow), int(round(lag / dt)))
        cols.append(np.concatenate([np.repeat(slow[:1], k, axis=0), slow[: len(slow) - k]]))
    return np.column_stack(cols)


def _ridge(X: np.ndarray, y: np.ndarray) -> np.ndarray:
    scale = np.sqrt(np.sum(X * X, axis=0))
    scale = np.where(scale > 0, scale, 1.0)
    A = X / scale
    k = A.shape[1]
    return np.linalg.solve(A.T @ A + RIDGE * np.eye(k), A.T @ y) / scale[:, None]


def fit_wave_drift(err: np.ndarray, X: np.ndarray, fit: np.ndarray, held: np.ndarray, dt: float,
                   min_r2: float, axes: tuple[bool, bool, bool] = (True, True, True)) -> WaveDrift:
    """Fit on the samples `fit`, score on `held` (boolean masks over the log): the slow part of the equation error
    `err` (n, 3) against that of the regressors X (n, k), means over SLOW_S of both; only `axes` may keep theirs."""
    ok = np.all(np.isfinite(err), axis=1)
    slow = max(1, int(round(SLOW_S / dt)))
    target = moving_average(np.where(ok[:, None], err, 0.0), slow)
    X = moving_average(X, slow)  # both sides as slow: the coefficients then apply to X itself (a linear map)
    fit, held = fit & ok, held & ok
    k = X.shape[1]
    none = WaveDrift(np.zeros((k, 3)), np.zeros(k), np.full(3, np.nan), np.zeros(3, dtype=bool))
    min_n = int(round(3 * SLOW_S / dt))
    if fit.sum() < min_n or held.sum() < min_n:
        return none
    mean, ym = X[fit].mean(axis=0), target[fit].mean(axis=0)
    coef = _ridge(X[fit] - mean, target[fit] - ym)
    yh = target[held] - target[held].mean(axis=0)
    rest = yh - (X[held] - X[held].mean(axis=0)) @ coef
    r2 = 1.0 - np.sum(rest**2, axis=0) / np.maximum(np.sum(yh**2, axis=0), 1e-30)
    used = (r2 >= min_r2) & np.asarray(axes, dtype=bool)
    return WaveDrift(np.where(used[None, :], coef, 0.0), mean, r2, used)
