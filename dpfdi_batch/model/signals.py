"""Smoothing and differentiation of gridded signals (Savitzky-Golay), and the exponential mean, shared by the
ingest, the wind fit and detection. numpy only: scipy.signal alone took most of the tool's start-up (0.8 s of a
1.3 s import), paid by every `analyze`."""

from __future__ import annotations

from math import factorial

import numpy as np

EXP_BLOCK_GAIN = 1e3  # the exponential mean's blocks are as long as the decay keeps within this factor


def savgol_filter(x: np.ndarray, window: int, order: int, deriv: int = 0, delta: float = 1.0) -> np.ndarray:
    """Savitzky-Golay filter of a 1-D signal, as scipy.signal.savgol_filter(x, window, order, deriv, delta) gives it
    (its default mode "interp": the first and last half windows take the polynomial fitted to the first and last
    whole window)."""
    x = np.asarray(x, dtype=float)
    if window % 2 == 0 or not order < window <= len(x):
        raise ValueError(f"savgol_filter: window {window} must be odd, above order {order} and at most {len(x)}")
    half = window // 2
    k = np.arange(-half, half + 1, dtype=float)
    coef = np.linalg.pinv(np.vander(k, order + 1, increasing=True))[deriv] * factorial(deriv) / delta**deriv
    out = np.empty_like(x)
    out[half: len(x) - half] = np.correlate(x, coef, mode="valid")
    for lo, at in ((0, slice(0, half)), (len(x) - window, slice(len(x) - half, len(x)))):
        fit = np.polynomial.polynomial.Polynomial.fit(np.arange(window), x[lo: lo + window], order,
                                                      domain=[0, window - 1], window=[0, window - 1])
        out[at] = fit.deriv(deriv)(np.arange(at.start, at.stop) - lo) / delta**deriv
    return out


def exponential_mean(x: np.ndarray, factor: float, start: np.ndarray) -> np.ndarray:
    """y_t = c y_(t-1) + (1 - c) x_t along axis 0 of x (n, ...), c = `factor`, from y_(-1) = `start`: in blocks over
    which c^-j stays below EXP_BLOCK_GAIN, each a scaled cumulative sum (a loop over blocks, not samples)."""
    x = np.asarray(x, dtype=float)
    c = float(factor)
    if c <= 0.0:
        return (1.0 - c) * x
    block = max(1, int(np.log(EXP_BLOCK_GAIN) / -np.log(c)) if c < 1.0 else len(x))
    out = np.empty_like(x)
    prev = np.asarray(start, dtype=float).reshape(x.shape[1:])
    shape = (-1,) + (1,) * (x.ndim - 1)
    for lo in range(0, len(x), block):
        seg = x[lo: lo + block]
        j = np.arange(1, len(seg) + 1, dtype=float).reshape(shape)
        grow = c ** -(j - 1)  # c^-(j-1) for the j-th sample of the block
        y = (1.0 - c) * np.cumsum(seg * grow, axis=0) / grow + c**j * prev
        out[lo: lo + block] = y
        prev = y[-1]
    return out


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


def _prefix_sums(a: np.ndarray) -> np.ndarray:
    """(n + 1, ...) sums of the first 0, 1, ..., n samples of `a` along axis 0."""
    return np.cumsum(np.concatenate([np.zeros((1, *a.shape[1:])), a]), axis=0)


def moving_average(a: np.ndarray, n: int) -> np.ndarray:
    """Centred moving average over n samples along axis 0 (edges use what is there)."""
    a = np.asarray(a, dtype=float)
    c = _prefix_sums(a)
    i = np.arange(len(a))
    lo, hi = np.clip(i - n // 2, 0, len(a)), np.clip(i + n - n // 2, 0, len(a))
    shape = (-1,) + (1,) * (a.ndim - 1)
    return (c[hi] - c[lo]) / (hi - lo).reshape(shape)


def trailing_mean(a: np.ndarray, n: int) -> np.ndarray:
    """Mean of the last n samples (fewer at the start) along axis 0."""
    c = _prefix_sums(np.asarray(a, dtype=float))
    i = np.arange(1, len(a) + 1)
    lo = np.maximum(i - n, 0)
    return (c[i] - c[lo]) / (i - lo).reshape((-1,) + (1,) * (a.ndim - 1))
