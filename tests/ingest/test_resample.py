"""The resampling's as-of lookups (numpy searchsorted on the sorted sample times) give what polars' as-of joins give,
on irregular samples with gaps, repeated times and values out of order; and cleaning skips no step it needs."""

import numpy as np
import polars as pl

from dpfdi_batch.ingest.resample import clean, hold, interpolate


def _joined(grid: np.ndarray, df: pl.DataFrame, fields: list[str], strategy: str) -> tuple[np.ndarray, dict]:
    g = pl.DataFrame({"log_time_ns": grid})
    src = df.select("log_time_ns", *fields).with_columns(pl.col("log_time_ns").alias("_t"))
    j = g.join_asof(src, on="log_time_ns", strategy=strategy)
    return j["_t"].to_numpy(allow_copy=True).astype(float), {f: j[f].to_numpy(allow_copy=True).astype(float)
                                                             for f in fields}


def _polars_interpolate(grid, df, fields, max_gap_ns):
    """The as-of join form the resampling had before (the reference)."""
    tb, vb = _joined(grid, df, fields, "backward")
    tf, vf = _joined(grid, df, fields, "forward")
    tg = grid.astype(float)
    valid = np.isfinite(tb) & np.isfinite(tf) & ((tf - tb) <= max_gap_ns)
    w = np.where(tf > tb, (tg - tb) / np.where(tf > tb, tf - tb, 1.0), 0.0)
    return {f: np.where(valid, vb[f] + w * (vf[f] - vb[f]), np.nan) for f in fields}, valid


def _samples(seed: int) -> tuple[np.ndarray, pl.DataFrame]:
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.choice([0, 50, 100, 100, 100, 2_000], size=3000)) * 1_000_000  # ns: repeats and gaps
    t[rng.integers(0, len(t), 20)] -= 300_000_000  # some out of order
    frame = pl.DataFrame({"a": rng.normal(size=len(t)), "b": rng.normal(size=len(t))})
    frame = frame.with_columns(pl.when(pl.int_range(pl.len()) % 97 == 0).then(None).otherwise(pl.col("a")).alias("a"))
    return t, frame


def test_interpolation_and_hold_equal_the_as_of_joins():
    for seed in range(5):
        t, frame = _samples(seed)
        df, q = clean("/x", t, frame, ["a", "b"], 500_000_000)
        assert q.out_of_order > 0 and q.non_finite > 0 and q.duplicates >= 0
        assert (np.diff(df["log_time_ns"].to_numpy()) >= 0).all()
        grid = np.arange(t.min() - 10**9, t.max() + 10**9, 250_000_000, dtype=np.int64)
        got, ok = interpolate(grid, df, ["a", "b"], 500_000_000)
        ref, ref_ok = _polars_interpolate(grid, df, ["a", "b"], 500_000_000)
        assert np.array_equal(ok, ref_ok) and ok.any() and not ok.all()
        for f in ("a", "b"):
            assert np.array_equal(got[f], ref[f], equal_nan=True)
        held, held_ok = hold(grid, df, ["a"], 500_000_000)
        tb, vb = _joined(grid, df, ["a"], "backward")
        ref_ok = np.isfinite(tb) & ((grid - tb) <= 500_000_000)
        assert np.array_equal(held_ok, ref_ok)
        assert np.array_equal(held["a"], np.where(ref_ok, vb["a"], np.nan), equal_nan=True)


def test_cleaning_a_clean_topic_and_a_messy_one():
    t = np.arange(0, 10_000, 100, dtype=np.int64) * 1_000_000
    frame = pl.DataFrame({"a": np.arange(len(t), dtype=float)})
    df, q = clean("/x", t, frame, ["a"], 10**9)
    assert df.height == len(t) and (q.duplicates, q.out_of_order, q.non_finite) == (0, 0, 0)
    messy = np.concatenate([t, t[:5]])  # the first five logged twice, after the rest
    df, q = clean("/x", messy, pl.DataFrame({"a": np.concatenate([frame["a"], frame["a"][:5]])}), ["a"], 10**9)
    assert df.height == len(t) and q.duplicates == 5 and q.out_of_order == 1
    assert np.array_equal(df["log_time_ns"].to_numpy(), t)


def test_repeated_rows_are_dropped_as_unique_drops_them():
    for seed in range(5):
        t, frame = _samples(seed)
        rng = np.random.default_rng(seed + 100)
        copies = rng.integers(0, len(t), 200)  # exact repeats, some logged again right after, some later
        t = np.concatenate([t, t[copies]])
        frame = pl.concat([frame, frame[copies]])
        df, q = clean("/x", t, frame, ["a", "b"], 500_000_000)
        ref = (frame.with_columns(pl.Series("log_time_ns", t)).with_row_index("_o").sort("log_time_ns", "_o")
               .drop("_o").unique(maintain_order=True))
        assert q.duplicates == len(t) - ref.height > 0
        assert df.equals(ref.filter(pl.col("a").is_not_null()))


def _whole_log_clean(t: np.ndarray, frame: pl.DataFrame, max_gap_ns: int) -> tuple:
    """Quality figures made over the whole topic at once (what cleaning a block at a time must equal)."""
    steps = np.diff(t)
    back = steps[steps < 0]
    ts = np.sort(t[np.isfinite(frame["a"].to_numpy())], kind="stable")
    d = np.diff(ts)
    gaps = tuple((int(ts[i]), int(ts[i + 1])) for i in np.flatnonzero(d > max_gap_ns))
    return len(back), float(-back.min() / 1e9), gaps, float(1e9 / np.median(d[d > 0]))


def test_cleaning_and_unwrapping_a_block_at_a_time_equal_the_whole_topic_at_once(monkeypatch):
    """A long topic's steps, gaps and unwrapped angles are made in blocks (of 2 ** 20 samples; 7 here, so that
    gaps, backward steps and wraps fall on the blocks' edges): the same quality figures and, to the bit, the same
    interpolated heading as numpy's whole-array unwrap gives."""
    from dpfdi_batch.ingest import resample

    rng = np.random.default_rng(7)
    t = np.cumsum(rng.choice([100, 100, 100, 2_000], size=500)) * 1_000_000
    t[[6, 13, 27, 100, 301]] -= 500_000_000  # backward steps on blocks of 7's edges and inside them
    heading = np.pi - np.mod(np.pi - np.cumsum(rng.normal(0, 1.2, len(t))), 2 * np.pi)  # wraps often
    heading[::9] = np.pi
    frame = pl.DataFrame({"a": heading})
    grid = np.arange(t.min(), t.max(), 250_000_000, dtype=np.int64)
    whole_df, whole_q = clean("/x", t, frame, ["a"], 10**9)
    ref, ref_ok = interpolate(grid, whole_df, ["a"], 10**9, unwrap=("a",))
    monkeypatch.setattr(resample, "BLOCK", 7)
    df, q = clean("/x", t, frame, ["a"], 10**9)
    assert q == whole_q and (q.out_of_order, q.largest_backward_jump_s, q.gaps, q.median_rate_hz) == \
        _whole_log_clean(t, frame, 10**9)
    assert q.out_of_order > 3 and len(q.gaps) > 3
    got, ok = interpolate(grid, df, ["a"], 10**9, unwrap=("a",))
    assert ok.any() and np.array_equal(ok, ref_ok) and np.array_equal(got["a"], ref["a"], equal_nan=True)
    x = df["a"].to_numpy()
    unwrapped = np.unwrap(x)
    assert np.array_equal(resample.unwrap_in_place(x.copy()), unwrapped) and np.ptp(unwrapped) > 4 * np.pi
