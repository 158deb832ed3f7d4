"""Tried for issue 11, not adopted: a test on the force balance instead of the motion. Per window, each thruster's
loss is estimated from the equation error (M nu' + D nu - T u - tau_wind, less the trailing bias) projected on that
thruster's commanded force, weighted by the inverse noise per axis; the statistic is the largest loss evidence
(estimate over its standard error), normalised per log by its median and MAD. It is set against the default's own
window ratio (peak residual over the limit) at the same number of fault-free excursions, on the tuning seeds: the
detection rate, before any confirmation, of total and 50 % losses at 15 % load or more within 120 s of onset.

    python -m benchmarks.fdi.force_signature      # writes benchmarks/results/fdi-force-signature.json; ~4 min
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor

import numpy as np

from dpfdi_batch.fdi.analysis import analyze_voyage
from dpfdi_batch.fdi.calibration import bias_samples
from dpfdi_batch.fdi.detection import trailing_bias

from .matrix import matrix
from .run import WINDOWS_DEFAULT, load_case, true_failures, write_probe_results

WINDOWS_S = (60.0, 120.0)
FORCE_LEVELS = (3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 12.0, 15.0, 20.0)
RATIO_LEVELS = (0.8, 1.0, 1.2, 1.5, 2.0)
SEEN_S = 120.0  # a failure counts as seen when a window starting from 30 s before to this after its onset exceeds
MERGE_S = 60.0  # exceedances of fault-free windows closer than this are one excursion


def force_evidence(analysis, window_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Window start times (s) and the largest per-thruster loss evidence of each window, normalised by the log's
    median and MAD."""
    voyage, cal, config = analysis.voyage, analysis.calibration, analysis.method
    err, n = np.nan_to_num(cal.err), voyage.frame.height
    W = int(round(window_s / voyage.dt))
    starts = analysis.verdicts.starts[analysis.verdicts.starts + W <= n]
    bias = trailing_bias(err, voyage.valid, starts, *bias_samples(config, voyage.dt))
    F = analysis.drive.forces_each().transpose(1, 0, 2)  # (n, N, 3) per unit of command
    w = 1.0 / (1.4826 * np.median(np.abs(err - np.median(err, axis=0)), axis=0)) ** 2

    def window_sum(x):
        c = np.concatenate([np.zeros((1, *x.shape[1:])), np.cumsum(x, axis=0)])
        return c[starts + W] - c[starts]

    num = window_sum(np.einsum("njk,nk,k->nj", F, err, w)) - np.einsum("bjk,bk->bj", window_sum(F * w), bias)
    den = window_sum(np.einsum("njk,njk,k->nj", F, F, w))
    z = (-num / np.sqrt(np.maximum(den, 1e-9))).max(axis=1)
    med = np.median(z)
    return voyage.t_s[starts], (z - med) / (1.4826 * np.median(np.abs(z - med)))


def _case(case) -> dict:
    vessel, sc, voyage = load_case(case)
    analysis = analyze_voyage(voyage, WINDOWS_DEFAULT)  # the windows' default, as when it was measured
    failures = true_failures(case, vessel, sc, voyage)
    v = analysis.verdicts
    series = {"ratio": (voyage.t_s[v.starts], v.ratio_max)}
    for W in WINDOWS_S:
        series[f"force {W:g} s"] = force_evidence(analysis, W)
    return {"case": case.name, "hours": voyage.duration_s / 3600.0, "series": series,
            "failures": [(f.onset_s, f.end_s, f.effectiveness, f.load) for f in failures]}


def score_series(cases: list[dict], key: str, level: float) -> dict:
    """Fault-free excursions of one statistic above `level`, and the share of total and 50 % losses at 15 % load or
    more it sees within SEEN_S of onset, over cases of {"series": {key: (t, x)}, "failures": [...], "hours"}."""
    excursions, seen = 0, {"total": [], "loss50": []}
    for c in cases:
        t, x = c["series"][key]
        free = np.ones(len(t), dtype=bool)
        for onset, end, eff, load in c["failures"]:
            free &= ~((t + 60.0 > onset) & (t < (np.inf if end is None else end) + 60.0))
            if onset > 0 and load is not None and load >= 0.15:  # effectiveness of the command: 0, or about 0.5
                near = (t >= onset - 30.0) & (t <= onset + SEEN_S)
                seen["total" if eff < 0.1 else "loss50"].append(bool(np.any(x[near] > level)))
        over = t[free & (x > level)]
        excursions += 0 if not len(over) else 1 + int(np.sum(np.diff(over) > MERGE_S))
    hours = sum(c["hours"] for c in cases)
    return {"statistic": key, "level": level, "fault_free_excursions": excursions,
            "per_hour": round(excursions / hours, 4), "total_seen": round(float(np.mean(seen["total"])), 3),
            "loss50_seen": round(float(np.mean(seen["loss50"])), 3), "total_n": len(seen["total"]),
            "loss50_n": len(seen["loss50"])}


def main() -> int:
    wanted = [c for c in matrix("tune") if c.condition["kind"] != "predegraded"
              and c.condition.get("severity") != "loss30"]
    with ProcessPoolExecutor(2) as pool:
        cases = list(pool.map(_case, wanted))
    rows = [score_series(cases, "ratio", q) for q in RATIO_LEVELS]
    rows += [score_series(cases, f"force {W:g} s", q) for W in WINDOWS_S for q in FORCE_LEVELS]
    out = {"command": "python -m benchmarks.fdi.force_signature", "logs": len(cases), "rows": rows}
    return write_probe_results("fdi-force-signature.json", out)


if __name__ == "__main__":
    raise SystemExit(main())
