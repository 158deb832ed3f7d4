"""Each vessel's thruster health across voyages: a history of the per-voyage estimates against the vessel's
baseline (fdi/baseline.py), and a trend test that flags a thruster group getting worse before it fails.

The test is Mann-Kendall's (Kendall's tau of effectiveness against voyage order, one-sided) with Sen's slope for
the size of the decline: both rank-based, so one voyage whose estimate is off (weather the baseline curves do not
cover) neither makes nor hides a trend. Only voyages measured against the same baseline are compared. The
estimate depends on the weather a voyage saw (its mean relative wind speed and angle are kept beside it); a
month whose weather drifts night after night can show a trend of its own (benchmarks/fleet/fouling.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import polars as pl
from scipy import stats

HISTORY_SCHEMA = {"vessel": pl.String, "input": pl.String, "log_start_ns": pl.Int64, "duration_s": pl.Float64,
                  "group": pl.String, "thrusters": pl.String, "effectiveness": pl.Float64, "stderr": pl.Float64,
                  "load": pl.Float64, "baseline_voyage": pl.String, "baseline_start_ns": pl.Int64,
                  "wind_speed_mps": pl.Float64, "wind_angle_deg": pl.Float64, "summary": pl.String}


@dataclass(frozen=True)
class TrendRule:
    """Flag a group whose effectiveness declines by at least `decline` over its last `voyages` voyages (at
    least `min_voyages` of them estimated), with a one-sided Kendall p-value below `alpha`."""

    decline: float = 0.10
    voyages: int = 30
    min_voyages: int = 10
    alpha: float = 0.01

    def text(self) -> str:
        return (f"flagged when effectiveness falls by {self.decline:.0%} or more (Sen's slope) over the last "
                f"{self.voyages} voyages, at least {self.min_voyages} estimated, with a one-sided Mann-Kendall "
                f"p-value below {self.alpha:g}")


DEFAULT_RULE = TrendRule()


@dataclass(frozen=True)
class Trend:
    """The test on one group of one vessel; `slope` per voyage, `decline` = -slope over the voyages tested."""

    vessel: str
    group: str
    thrusters: str
    voyages: int
    first_start_ns: int
    last_start_ns: int
    tau: float | None
    p_value: float | None
    slope: float | None
    intercept: float | None
    decline: float | None
    latest: float | None  # Sen's line at the last voyage tested
    flagged: bool
    baseline_voyage: str
    note: str = ""


def history_rows(vessel: str, input_name: str, start_ns: int | None, duration_s: float | None, baseline: dict,
                 summary_path: str) -> list[dict]:
    """One row per thruster group of a voyage's `thruster_health_baseline` (summary.baseline_record)."""
    if not isinstance(baseline, dict) or not isinstance(baseline.get("groups"), dict):
        return []
    cond = baseline.get("conditions") if isinstance(baseline.get("conditions"), dict) else {}
    return [{"vessel": str(vessel), "input": str(input_name), "log_start_ns": int(start_ns or 0),
             "duration_s": duration_s, "group": str(group), "thrusters": ", ".join(g.get("thrusters", [])),
             "effectiveness": g.get("effectiveness"), "stderr": g.get("stderr"), "load": g.get("load"),
             "baseline_voyage": str(baseline.get("voyage")), "baseline_start_ns": baseline.get("log_start_ns"),
             "wind_speed_mps": cond.get("wind_speed_mps"), "wind_angle_deg": cond.get("wind_angle_deg"),
             "summary": summary_path}
            for group, g in baseline["groups"].items()]


def merge_history(old: pl.DataFrame | None, rows: list[dict]) -> pl.DataFrame:
    """The history with `rows` in place of any earlier rows of the same voyage (input and start), by start."""
    new = pl.DataFrame(rows, schema=HISTORY_SCHEMA)
    if old is not None and old.height:
        old = old.with_columns([pl.lit(None, dtype=t).alias(c) for c, t in HISTORY_SCHEMA.items()
                                if c not in old.columns])  # a history written before a column existed
        old = old.select(list(HISTORY_SCHEMA)).cast(HISTORY_SCHEMA)
        old = old.join(new.select("input", "log_start_ns").unique(), on=["input", "log_start_ns"], how="anti")
        new = pl.concat([old, new])
    return new.sort("vessel", "log_start_ns", "group")


def trends(history: pl.DataFrame, rule: TrendRule = DEFAULT_RULE) -> list[Trend]:
    """The trend test per vessel and group, on the voyages measured against the latest voyage's baseline."""
    out = []
    for (vessel,), hv in history.sort("log_start_ns").group_by(["vessel"], maintain_order=True):
        baseline = hv["baseline_voyage"][-1]
        hv = hv.filter(pl.col("baseline_voyage") == baseline)
        for (group,), hg in hv.group_by(["group"], maintain_order=True):
            hg = hg.filter(pl.col("effectiveness").is_not_null()).tail(rule.voyages)
            out.append(_trend(str(vessel), str(group), hg, baseline, rule))
    return sorted(out, key=lambda t: (not t.flagged, t.vessel, t.group))


def _trend(vessel: str, group: str, hg: pl.DataFrame, baseline: str, rule: TrendRule) -> Trend:
    n = hg.height
    thrusters = hg["thrusters"][-1] if n else ""
    first, last = (int(hg["log_start_ns"][0]), int(hg["log_start_ns"][-1])) if n else (0, 0)
    if n < rule.min_voyages:
        return Trend(vessel, group, thrusters, n, first, last, None, None, None, None, None, None, False, baseline,
                     f"{n} voyages estimated, {rule.min_voyages} needed")
    y = hg["effectiveness"].to_numpy()
    x = np.arange(n, dtype=float)
    tau, p = stats.kendalltau(x, y, alternative="less")
    sen = stats.theilslopes(y, x)
    decline = float(-sen.slope * (n - 1))
    flagged = bool(p < rule.alpha and decline >= rule.decline)
    return Trend(vessel, group, thrusters, n, first, last, float(tau), float(p), float(sen.slope),
                 float(sen.intercept), decline, float(sen.intercept + sen.slope * (n - 1)), flagged, baseline)
