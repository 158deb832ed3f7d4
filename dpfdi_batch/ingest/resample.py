"""Resampling of irregular topics onto one uniform time grid, with polars.

Pure functions: they take a topic's log times and fields and return cleaned, gridded columns plus
what was wrong with them (duplicates, samples out of order, non-finite values, gaps).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import polars as pl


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
    """Sort by time, drop exact duplicates and rows with non-finite fields; report each."""
    t = np.asarray(log_time_ns, dtype=np.int64)
    steps = np.diff(t)
    back = steps[steps < 0]
    df = frame.select(fields).with_columns(pl.Series("log_time_ns", t)).with_row_index("_order")
    df = df.sort("log_time_ns", "_order").drop("_order")
    n0 = df.height
    df = df.unique(maintain_order=True)
    duplicates = n0 - df.height
    finite = pl.all_horizontal([pl.col(f).is_not_null() & pl.col(f).is_finite() for f in fields])
    n1 = df.height
    df = df.filter(finite)
    non_finite = n1 - df.height
    ts = df["log_time_ns"].to_numpy()
    d = np.diff(ts)
    where = np.flatnonzero(d > max_gap_ns)
    gaps = tuple((int(ts[i]), int(ts[i + 1])) for i in where)
    pos = d[d > 0]
    rate = float(1e9 / np.median(pos)) if len(pos) else 0.0
    q = SignalQuality(topic, len(t), duplicates, len(back), float(-back.min() / 1e9) if len(back) else 0.0,
                      non_finite, gaps, rate)
    return df, q


def interpolate(grid_ns: np.ndarray, df: pl.DataFrame, fields: list[str], max_gap_ns: int,
                unwrap: tuple[str, ...] = ()) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Linear interpolation onto the grid; a grid point between samples further apart than `max_gap_ns`,
    or outside the topic's time span, is invalid. Fields in `unwrap` are angles (rad): unwrapped before,
    wrapped to (-pi, pi] after."""
    if unwrap:
        df = df.with_columns([pl.Series(f, np.unwrap(df[f].to_numpy())) for f in unwrap])
    grid = pl.DataFrame({"log_time_ns": np.asarray(grid_ns, dtype=np.int64)})
    src = df.select("log_time_ns", *fields).with_columns(pl.col("log_time_ns").alias("_t"))
    b = grid.join_asof(src, on="log_time_ns", strategy="backward")
    f = grid.join_asof(src, on="log_time_ns", strategy="forward")
    tb, tf = b["_t"].to_numpy(allow_copy=True).astype(float), f["_t"].to_numpy(allow_copy=True).astype(float)
    tg = grid["log_time_ns"].to_numpy().astype(float)
    valid = np.isfinite(tb) & np.isfinite(tf) & ((tf - tb) <= max_gap_ns)
    span = np.where(tf > tb, tf - tb, 1.0)
    w = np.where(tf > tb, (tg - tb) / span, 0.0)
    out = {}
    for name in fields:
        vb = b[name].to_numpy(allow_copy=True).astype(float)
        vf = f[name].to_numpy(allow_copy=True).astype(float)
        v = vb + w * (vf - vb)
        if name in unwrap:
            v = np.pi - np.mod(np.pi - v, 2 * np.pi)
        out[name] = np.where(valid, v, np.nan)
    return out, valid


def hold(grid_ns: np.ndarray, df: pl.DataFrame, fields: list[str], max_age_ns: int) -> tuple[dict[str, np.ndarray],
                                                                                          np.ndarray]:
    """Zero-order hold (commands keep their last value); invalid once the last value is older than
    `max_age_ns` or before the first sample."""
    grid = pl.DataFrame({"log_time_ns": np.asarray(grid_ns, dtype=np.int64)})
    src = df.select("log_time_ns", *fields).with_columns(pl.col("log_time_ns").alias("_t"))
    b = grid.join_asof(src, on="log_time_ns", strategy="backward")
    tb = b["_t"].to_numpy(allow_copy=True).astype(float)
    valid = np.isfinite(tb) & ((grid["log_time_ns"].to_numpy() - tb) <= max_age_ns)
    out = {name: np.where(valid, b[name].to_numpy(allow_copy=True).astype(float), np.nan) for name in fields}
    return out, valid


def invalid_spans(t_s: np.ndarray, valid: np.ndarray) -> list[tuple[float, float]]:
    """Contiguous invalid stretches of a grid as (start_s, end_s)."""
    bad = ~valid
    if not bad.any():
        return []
    edges = np.diff(np.concatenate([[0], bad.astype(np.int8), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return [(float(t_s[a]), float(t_s[b])) for a, b in zip(starts, ends, strict=True)]
