"""Smoothing and differentiation of gridded signals (Savitzky-Golay), shared by the wind fit and detection."""

from __future__ import annotations

import numpy as np
from scipy.signal import savgol_filter


def _window(seconds: float, dt: float, n: int) -> int:
    w = max(5, int(round(seconds / dt)) | 1)
    return min(w, n if n % 2 else n - 1)


def smooth(a: np.ndarray, dt: float, seconds: float, deriv: int = 0, angle: bool = False) -> np.ndarray:
    """Savitzky-Golay (quadratic) smoothing or derivative along axis 0 over `seconds`; NaNs are bridged
    by linear interpolation first (callers keep their own validity mask). Angles are unwrapped."""
    a = np.asarray(a, dtype=float)
    if a.ndim == 1:
        return smooth(a[:, None], dt, seconds, deriv, angle)[:, 0]
    out = np.empty_like(a)
    idx = np.arange(len(a))
    for j in range(a.shape[1]):
        col = a[:, j]
        ok = np.isfinite(col)
        if ok.sum() < 5:
            out[:, j] = np.nan
            continue
        col = np.interp(idx, idx[ok], col[ok])
        if angle:
            col = np.unwrap(col)
        out[:, j] = savgol_filter(col, _window(seconds, dt, len(col)), 2, deriv=deriv, delta=dt)
    return out


def moving_average(a: np.ndarray, n: int) -> np.ndarray:
    """Centred moving average over n samples along axis 0 (edges use what is there)."""
    a = np.asarray(a, dtype=float)
    c = np.cumsum(np.concatenate([np.zeros((1, *a.shape[1:])), a]), axis=0)
    i = np.arange(len(a))
    lo, hi = np.clip(i - n // 2, 0, len(a)), np.clip(i + n - n // 2, 0, len(a))
    shape = (-1,) + (1,) * (a.ndim - 1)
    return (c[hi] - c[lo]) / (hi - lo).reshape(shape)
