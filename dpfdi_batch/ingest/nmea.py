"""NMEA 0183 sentences in a string field, parsed as columns: GGA and GNS position (decimal degrees), HDT and THS
heading (deg), MWV wind (angle deg, speed m/s, true or relative). Vectorised over the topic: checksums by an
XOR reduction over the sentences' bytes, fields by polars string splits. Sentences of other types, with a bad
checksum or flagged invalid are counted and left out."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import polars as pl

SPEED_UNITS = {"N": 1852.0 / 3600.0, "M": 1.0, "K": 1000.0 / 3600.0}  # knots, m/s, km/h -> m/s


@dataclass(frozen=True)
class Parsed:
    """Rows of the kinds asked for, as columns; the mask of the input rows they came from; what was left out."""

    frame: pl.DataFrame
    rows: np.ndarray  # bool (n,) of the input
    bad_checksum: int


def checksum_ok(sentences: pl.Series) -> np.ndarray:
    """True where the sentence's `*hh` checksum is the XOR of the characters between `$` (or `!`) and `*`; a
    sentence without a checksum passes (it is optional in NMEA 0183)."""
    frame = pl.DataFrame({"s": sentences.fill_null("")}).with_columns(
        star=pl.col("s").str.find("*", literal=True))
    frame = frame.with_columns(
        body=pl.when(pl.col("star") > 0).then(pl.col("s").str.slice(1, pl.col("star") - 1)).otherwise(pl.lit("")),
        given=pl.col("s").str.extract(r"\*([0-9A-Fa-f]{2})", 1).str.to_integer(base=16, strict=False))
    lengths = frame["body"].str.len_bytes().to_numpy().astype(np.int64)
    has = frame["star"].fill_null(-1).to_numpy() > 0
    xor = np.zeros(len(frame), dtype=np.int64)
    full = np.flatnonzero(lengths > 0)
    if len(full):
        blob = np.frombuffer("".join(frame["body"].to_list()).encode("utf-8"), dtype=np.uint8)
        starts = (np.cumsum(lengths) - lengths)[full]  # bodies lie end to end: each runs to the next start
        xor[full] = np.bitwise_xor.reduceat(blob, starts)
    given = frame["given"].fill_null(-1).to_numpy()
    return ~has | (given == xor)


def parse(sentences: pl.Series, kinds: tuple[str, ...]) -> Parsed:
    """The sentences of `kinds` (e.g. ("GGA", "GNS")) as a frame of their comma fields `f1`, `f2`, ... (strings),
    the checksum stripped; the talker (GP, GN, HE...) is any."""
    s = sentences.cast(pl.String, strict=False).fill_null("").str.strip_chars()
    kind = s.str.slice(3, 3)
    mine = (s.str.slice(0, 1).is_in(["$", "!"]) & kind.is_in(list(kinds))).to_numpy()
    ok = checksum_ok(s)
    bad = int((mine & ~ok).sum())
    rows = mine & ok
    text = s.filter(pl.Series(rows)).str.replace(r"\*[0-9A-Fa-f]{2}$", "")
    parts = text.str.split(",")
    width = int(parts.list.len().max() or 0) if len(parts) else 0
    frame = pl.DataFrame({"kind": text.str.slice(3, 3),
                          **{f"f{i}": parts.list.get(i, null_on_oob=True) for i in range(1, width)}})
    return Parsed(frame, rows, bad)


def _num(frame: pl.DataFrame, col: str) -> pl.Expr:
    if col not in frame.columns:
        return pl.lit(None, dtype=pl.Float64)
    return pl.col(col).cast(pl.Float64, strict=False)


def _degrees(value: pl.Expr, hemisphere: pl.Expr, negative: str) -> pl.Expr:
    """ddmm.mmmm (or dddmm.mmmm) and N/S or E/W as signed decimal degrees."""
    deg = (value / 100.0).floor()
    out = deg + (value - 100.0 * deg) / 60.0
    return pl.when(hemisphere == negative).then(-out).otherwise(out)


def _kept(p: Parsed, out: pl.DataFrame, wanted: np.ndarray | None = None
          ) -> tuple[pl.DataFrame, np.ndarray, int]:
    """The parsed sentences flagged `_ok` with every value present (and `wanted`), the input rows they came from,
    and how many were left out: bad checksums and unusable ones (a sentence not wanted is not an error)."""
    values = [c for c in out.columns if c != "_ok"]
    usable = out["_ok"].fill_null(False).to_numpy() & np.logical_and.reduce(
        [out[c].is_not_null().to_numpy() for c in values])
    wanted = np.ones(out.height, dtype=bool) if wanted is None else wanted
    keep = usable & wanted
    rows = p.rows.copy()
    rows[np.flatnonzero(p.rows)[~keep]] = False
    return out.filter(pl.Series(keep)).drop("_ok"), rows, p.bad_checksum + int((~usable & wanted).sum())


def position(sentences: pl.Series) -> tuple[pl.DataFrame, np.ndarray, int]:
    """GGA and GNS: `lat_deg`, `lon_deg` per usable sentence, the input rows used, the rows left out."""
    p = parse(sentences, ("GGA", "GNS"))
    f = p.frame
    if not f.height:
        return pl.DataFrame({"lat_deg": [], "lon_deg": []}), p.rows, p.bad_checksum
    # GGA: f6 fix quality (0: none); GNS: f6 mode letters (N: no fix for every system)
    quality = pl.col("f6") if "f6" in f.columns else pl.lit("")
    fixed = (pl.when(pl.col("kind") == "GGA").then(quality.cast(pl.String) != "0")
             .otherwise(~quality.cast(pl.String).str.contains(r"^N*$")))
    return _kept(p, f.select(_degrees(_num(f, "f2"), pl.col("f3"), "S").alias("lat_deg"),
                             _degrees(_num(f, "f4"), pl.col("f5"), "W").alias("lon_deg"), fixed.alias("_ok")))


def heading(sentences: pl.Series) -> tuple[pl.DataFrame, np.ndarray, int]:
    """HDT and THS: `heading_deg` (true), the input rows used, the rows left out (THS mode V: invalid)."""
    p = parse(sentences, ("HDT", "THS"))
    f = p.frame
    if not f.height:
        return pl.DataFrame({"heading_deg": []}), p.rows, p.bad_checksum
    mode = pl.col("f2").cast(pl.String) if "f2" in f.columns else pl.lit("")
    valid = pl.when(pl.col("kind") == "THS").then(mode != "V").otherwise(True)
    return _kept(p, f.select(_num(f, "f1").alias("heading_deg"), valid.alias("_ok")))


def wind(sentences: pl.Series, reference: str) -> tuple[pl.DataFrame, np.ndarray, int]:
    """MWV of the given reference ("relative": R, "true": T): `angle_deg` (coming from, clockwise off the bow),
    `speed_mps`, the input rows used, the rows left out (status V, unknown unit, or the other reference)."""
    p = parse(sentences, ("MWV",))
    f = p.frame
    if not f.height:
        return pl.DataFrame({"angle_deg": [], "speed_mps": []}), p.rows, p.bad_checksum
    ref = "R" if reference == "relative" else "T"
    factor = pl.col("f4").replace_strict(SPEED_UNITS, default=None, return_dtype=pl.Float64) \
        if "f4" in f.columns else pl.lit(None, dtype=pl.Float64)
    status = pl.col("f5").cast(pl.String) if "f5" in f.columns else pl.lit("A")
    mine = (f["f2"] == ref).fill_null(False).to_numpy() if "f2" in f.columns else np.zeros(f.height, dtype=bool)
    out = f.select(_num(f, "f1").alias("angle_deg"), (_num(f, "f3") * factor).alias("speed_mps"),
                   (status != "V").alias("_ok"))
    return _kept(p, out, mine)  # the other reference is not an error: a wind sensor may send both
