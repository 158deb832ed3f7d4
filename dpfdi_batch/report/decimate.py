"""Long series thinned for the eye: a line through each pixel column's minimum and maximum draws every peak that
the full series would, at a few thousand points whatever the log's length."""

from __future__ import annotations

import numpy as np

COLUMNS = 1500  # about the pixel width of a report figure


def _column_starts(t: np.ndarray, columns: int) -> np.ndarray:
    """Index of the first sample of each non-empty column of the time axis (`t` increasing)."""
    span = float(t[-1] - t[0]) or 1.0
    col = np.minimum(((t - t[0]) / span * columns).astype(np.int64), columns - 1)
    return np.flatnonzero(np.diff(col, prepend=-1))


def minmax(t: np.ndarray, y: np.ndarray, columns: int = COLUMNS) -> tuple[np.ndarray, np.ndarray]:
    """(t, y) with two points per column, its minimum and maximum (NaN ignored; a column of NaN stays a gap).
    `y` is (n,) or (n, k): every series of it on the same columns. Short series come back unchanged."""
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    if len(t) <= 2 * columns:
        return t, y
    starts = _column_starts(t, columns)
    with np.errstate(invalid="ignore"):
        lo = np.fmin.reduceat(y, starts, axis=0)
        hi = np.fmax.reduceat(y, starts, axis=0)
    tt = np.repeat(t[starts], 2)
    yy = np.empty((2 * len(starts), *y.shape[1:]))
    yy[0::2], yy[1::2] = lo, hi
    return tt, yy


def extremes(t: np.ndarray, x: np.ndarray, y: np.ndarray, columns: int = COLUMNS) -> np.ndarray:
    """Indices of the samples to draw a long 2-D track: per column of time, the points nearest to and farthest
    from the track's median position, in time order (every excursion kept)."""
    t = np.asarray(t, dtype=float)
    if len(t) <= 2 * columns:
        return np.arange(len(t))
    d = np.hypot(x - np.nanmedian(x), y - np.nanmedian(y))
    d = np.where(np.isfinite(d), d, np.nan)
    starts = _column_starts(t, columns)
    bounds = np.append(starts, len(t))
    col = np.repeat(np.arange(len(starts)), np.diff(bounds))
    order = np.lexsort((np.nan_to_num(d, nan=-1.0), col))  # by column, then distance
    far = order[bounds[1:] - 1]
    order_near = np.lexsort((np.nan_to_num(d, nan=np.inf), col))
    near = order_near[bounds[:-1]]
    return np.unique(np.concatenate([near, far]))
