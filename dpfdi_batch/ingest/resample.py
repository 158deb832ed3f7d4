"""Resampling of irregular topics onto one uniform time grid, with polars.

Pure functions: they take a topic's log times and fields and return cleaned, gridded columns plus
what was wrong with them (duplicates, samples out of order, non-finite values, gaps).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import polars as pl

BLOCK = 1 << 20  # samples a long topic's whole-length steps are made in at a time


@dataclass(frozen=True)
class SignalQuality:
    """What cleaning found in one topic; gaps are (start, end) in ns of log time."""

    topic: str
    count: int
    duplicates: int
    out_of_order: int
    largest_backward_jump_s: float
    non_finite: int
    gaps: tuple[tuple[int, int], ...]
    median_rate_hz: float


def clean(topic: str, log_time_ns: np.ndarray, frame: pl.DataFrame, fields: list[str],
          max_gap_ns: int) -> tuple[pl.DataFrame, SignalQuality]:
    """Sort by time, drop exact duplicates and rows with non-finite fields; report each. Each step only where it
    has something to do, so that a long clean topic is not copied or hashed whole."""
    t = np.asarray(log_time_ns, dtype=np.int64)
    back = _backward_steps(t)
    df = frame.select(fields).with_columns(pl.Series("log_time_ns", t))
    if len(back):
        df = df.with_row_index("_order").sort("log_time_ns", "_order").drop("_order")
    n0 = df.height
    df = _first_of_each_row(df)
    duplicates = n0 - df.height
    finite = pl.all_horizontal([pl.col(f).is_not_null() & pl.col(f).is_finite() for f in fields])
    n1 = df.height
    if not df.select(finite.all()).item():
        df = df.filter(finite)
    non_finite = n1 - df.height
    ts = df["log_time_ns"].to_numpy()
    gaps, pos = _gaps_and_steps(ts, max_gap_ns)
    rate = float(1e9 / np.median(pos, overwrite_input=True)) if len(pos) else 0.0
    q = SignalQuality(topic, len(t), duplicates, len(back), float(-back.min() / 1e9) if len(back) else 0.0,
                      non_finite, gaps, rate)
    return df, q


def _steps(t: np.ndarray):
    """The steps between successive times, a block at a time: (index of the block's first step, its steps)."""
    for lo in range(0, max(len(t) - 1, 0), BLOCK):
        yield lo, np.diff(t[lo: lo + BLOCK + 1])


def _backward_steps(t: np.ndarray) -> np.ndarray:
    """The negative steps between successive log times (a topic out of order), without holding every step."""
    back = [d[d < 0] for _, d in _steps(t) if (d < 0).any()]
    return np.concatenate(back) if back else np.zeros(0, dtype=np.int64)


def _gaps_and_steps(ts: np.ndarray, max_gap_ns: int) -> tuple[tuple[tuple[int, int], ...], np.ndarray]:
    """The gaps longer than `max_gap_ns` between successive sorted times, as (start, end), and every step that
    moves on (positive), in order; made a block at a time."""
    gaps, pos = [], []
    for lo, d in _steps(ts):
        gaps += [(int(ts[lo + i]), int(ts[lo + i + 1])) for i in np.flatnonzero(d > max_gap_ns)]
        pos.append(d[d > 0])
    return tuple(gaps), np.concatenate(pos) if pos else np.zeros(0, dtype=np.int64)


def _first_of_each_row(df: pl.DataFrame) -> pl.DataFrame:
    """`df` (sorted by log_time_ns) without exact repeats of a row, the first of each kept, in order: what
    `unique(maintain_order=True)` gives, looked for only among the rows that share their time with another (a repeat
    has its original's time), so that a long topic with a few repeated times is not hashed whole."""
    ts = df["log_time_ns"].to_numpy()
    same = ts[1:] == ts[:-1]
    if not same.any():
        return df
    tied = np.zeros(len(ts), dtype=bool)
    tied[1:] |= same
    tied[:-1] |= same
    where = np.flatnonzero(tied)
    first = df[where].select(pl.struct(pl.all()).is_first_distinct()).to_series().to_numpy()
    if first.all():  # the rows that share a time differ: nothing to drop, nothing to copy
        return df
    keep = np.ones(len(ts), dtype=bool)
    keep[where] = first
    return df.filter(pl.Series(keep))


def _last_at_or_before(ts: np.ndarray, grid_ns: np.ndarray) -> np.ndarray:
    """For each grid time, the index of the last sample at or before it (-1 where there is none): an as-of join
    backward on the sorted sample times."""
    return np.searchsorted(ts, grid_ns, side="right") - 1


def _at(values: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """values[idx] as floats (converted once taken), NaN where idx lies outside the samples."""
    inside = (idx >= 0) & (idx < len(values))
    out = np.full(len(idx), np.nan)
    out[inside] = values[idx[inside]]
    return out


def interpolate(grid_ns: np.ndarray, df: pl.DataFrame, fields: list[str], max_gap_ns: int,
                unwrap: tuple[str, ...] = ()) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Linear interpolation onto the grid; a grid point between samples further apart than `max_gap_ns`,
    or outside the topic's time span, is invalid. Fields in `unwrap` are angles (rad): unwrapped before,
    wrapped to (-pi, pi] after. `df` is sorted by log_time_ns (as `clean` leaves it)."""
    ts, grid = df["log_time_ns"].to_numpy(), np.asarray(grid_ns, dtype=np.int64)
    before, after = _last_at_or_before(ts, grid), np.searchsorted(ts, grid, side="left")  # after: first at or after
    tb, tf = _at(ts, before), _at(ts, after)  # as floats, taken before converting: only the grid's are converted
    tg = grid.astype(float)
    valid = np.isfinite(tb) & np.isfinite(tf) & ((tf - tb) <= max_gap_ns)
    span = np.where(tf > tb, tf - tb, 1.0)
    w = np.where(tf > tb, (tg - tb) / span, 0.0)
    out = {}
    for name in fields:
        x = df[name].to_numpy()
        if name in unwrap:
            x = unwrap_in_place(np.array(x, dtype=float))
        vb, vf = _at(x, before), _at(x, after)
        v = vb + w * (vf - vb)
        if name in unwrap:
            v = np.pi - np.mod(np.pi - v, 2 * np.pi)
        out[name] = np.where(valid, v, np.nan)
    return out, valid


def unwrap_in_place(x: np.ndarray) -> np.ndarray:
    """`np.unwrap(x)` (radians) written into `x` a block of samples at a time, the same values to the bit (its
    corrections summed in the same order), with one block's temporaries instead of five arrays of the whole log."""
    carry, prev = 0.0, None
    for lo in range(0, len(x), BLOCK):  # per block of a million samples, each step vectorised
        seg = x[lo: lo + BLOCK]
        dd = np.diff(seg, prepend=seg[:1] if prev is None else prev)  # the first: from the block before's last
        prev = seg[-1:].copy()
        correct = np.mod(dd + np.pi, 2 * np.pi) - np.pi
        np.copyto(correct, np.pi, where=(correct == -np.pi) & (dd > 0))
        correct -= dd
        np.copyto(correct, 0.0, where=np.abs(dd) < np.pi)
        correct[0] += carry
        np.cumsum(correct, out=correct)
        carry = float(correct[-1])
        seg += correct
    return x


def hold(grid_ns: np.ndarray, df: pl.DataFrame, fields: list[str], max_age_ns: int) -> tuple[dict[str, np.ndarray],
                                                                                          np.ndarray]:
    """Zero-order hold (commands keep their last value); invalid once the last value is older than
    `max_age_ns` or before the first sample. `df` is sorted by log_time_ns."""
    ts, grid = df["log_time_ns"].to_numpy(), np.asarray(grid_ns, dtype=np.int64)
    before = _last_at_or_before(ts, grid)
    tb = _at(ts, before)
    valid = np.isfinite(tb) & ((grid - tb) <= max_age_ns)
    out = {name: np.where(valid, _at(df[name].to_numpy(), before), np.nan) for name in fields}
    return out, valid


def invalid_spans(t_s: np.ndarray, valid: np.ndarray) -> list[tuple[float, float]]:
    """Contiguous invalid stretches of a grid as (start_s, end_s)."""
    bad = ~valid
    if not bad.any():
        return []
    edges = np.diff(np.concatenate([[0], bad.astype(np.int8), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return [(float(t_s[a]), float(t_s[b])) for a, b in zip(starts, ends, strict=True)]
