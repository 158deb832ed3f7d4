"""Can one log tell a thruster that was degraded before it started? Two estimators, measured on logs whose truth
is known (the tuning seeds' degraded-from-start logs and fault-free hours, hull and controller off the vessel file).

    python -m benchmarks.health.identifiability

Per thruster group, each estimates the share of its command the group delivers:
- `force balance`: least squares of the equation error (M nu' + D nu - T u - tau_wind, high-passed over 300 s to
  leave out current and slow wind-fit error) on each group's commanded force;
- `windowed output error`: the detection's 60 s windows with the group scaled by each value of a grid, the bias
  relearnt with that scaling, the value of least misfit over the whole log.
Both use the voyage's own wind fit, as a log with no stored profile has to; `--true-wind` hands them the
simulator's true wind curves instead (the best any stored profile could do) and writes
health-identifiability-truewind.json. Writes benchmarks/results/health-identifiability.json.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from dpfdi_batch.fdi.baseline import group_index
from dpfdi_batch.fdi.calibration import calibrate_voyage
from dpfdi_batch.fdi.detection import trailing_bias
from dpfdi_batch.fdi.methods import DEFAULT
from dpfdi_batch.ingest.voyage import build_voyage
from dpfdi_batch.logio.reader import read_log
from dpfdi_batch.model.signals import moving_average, smooth
from dpfdi_batch.model.windows import mode_residuals, valid_starts
from dpfdi_batch.simulator import parse_scenario, resolve_vessel

from ..fdi.matrix import TUNING_SEEDS, mismatched_fault_free, predegraded_cases
from ..fdi.run import ROOT, case_log

HIGH_PASS_S = 300.0
GRID = (0.3, 0.5, 0.7, 0.85, 1.0, 1.15)


def cases():
    return (predegraded_cases(("bow1", "stern2", "main_port"), TUNING_SEEDS)
            + predegraded_cases(("bow1", "stern2"), TUNING_SEEDS[:1], sea="calm")
            + mismatched_fault_free(1.0, TUNING_SEEDS[:1], ((10.0, "calm"), (10.0, "current"))))


def group_masks(vessel) -> dict[str, np.ndarray]:
    return dict(zip(*group_index(tuple(vessel.groups)), strict=True))


def force_balance(voyage, cal, masks) -> dict[str, float]:
    """Least squares of the high-passed equation error on each group's high-passed commanded force."""
    dt, drive = voyage.dt, cal.drive
    X = np.stack([drive.force(m) for m in masks.values()], axis=2)  # (n, 3, G)
    X = smooth(X.reshape(len(X), -1), dt, 20.0).reshape(X.shape)  # as the equation error's velocities are
    m = int(round(HIGH_PASS_S / dt))
    y = cal.err - moving_average(cal.err, m)
    Xh = X - moving_average(X.reshape(len(X), -1), m).reshape(X.shape)
    ok = voyage.valid & np.all(np.isfinite(y), axis=1)
    w = 1.0 / np.std(y[ok], axis=0)
    A = (Xh[ok] * w[None, :, None]).reshape(-1, X.shape[2])
    coef = np.linalg.lstsq(A, (y[ok] * w).reshape(-1), rcond=None)[0]  # err = -(1 - e) X
    return {g: float(1.0 + c) for g, c in zip(masks, coef, strict=True)}


def output_error(voyage, cal, masks) -> dict[str, float]:
    """The grid value of least misfit over non-overlapping windows, the bias relearnt with the group scaled."""
    S = int(round(DEFAULT.window_s / voyage.dt)) + 1
    memory = int(round(DEFAULT.bias_memory_s / voyage.dt))
    starts = valid_starts(voyage.valid, S, S - 1, lo=memory)
    out = {}
    for g, mask in masks.items():
        J = []
        for e in GRID:
            eff = 1.0 - (1.0 - e) * mask
            bias = trailing_bias(cal.err + cal.drive.force(1.0 - eff), voyage.valid, starts, memory)
            r = mode_residuals(cal.model, cal.drive, starts, S, eff[None], bias, DEFAULT.residual,
                               voyage.vessel.length_pp_m)[1][:, 0]
            J.append(float((r**2).mean()))
        out[g] = float(GRID[int(np.argmin(J))])
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, default=ROOT / "benchmarks" / "data" / "fdi")
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--true-wind", action="store_true", help="the simulator's true wind curves instead of the fit")
    args = ap.parse_args(argv)
    name = "health-identifiability-truewind.json" if args.true_wind else "health-identifiability.json"
    out = args.out or ROOT / "benchmarks" / "results" / name
    t0 = time.time()
    rows = []
    for case in cases():
        vessel, _ = resolve_vessel(case.vessel)
        sc = parse_scenario(case.doc, case.name)
        voyage = build_voyage(read_log(case_log(case, args.data)), vessel)
        truth_curve = sc.wind_curve(vessel.frontal_area_m2, vessel.lateral_area_m2) if args.true_wind else None
        cal = calibrate_voyage(voyage, DEFAULT, truth_curve)
        masks = group_masks(vessel)
        truth = sc.thrust_factor_array(len(vessel.names)).copy()
        for f in case.doc["failures"]:
            truth[vessel.names.index(f["thruster"])] *= f["effectiveness"]
        degraded = {vessel.groups[vessel.names.index(f["thruster"])] for f in case.doc["failures"]}
        rows.append({"case": case.name, "degraded_group": sorted(degraded),
                     "truth": {g: float(truth[m > 0].mean()) for g, m in masks.items()},
                     "force balance": force_balance(voyage, cal, masks),
                     "windowed output error": output_error(voyage, cal, masks)})
        print(case.name, rows[-1], flush=True)
    summary = {}
    for est in ("force balance", "windowed output error"):
        err = [abs(r[est][g] - r["truth"][g]) for r in rows for g in r["truth"]]
        deg = [r[est][g] for r in rows for g in r["degraded_group"]]
        healthy = [r[est][g] for r in rows for g in r["truth"] if g not in r["degraded_group"]]
        summary[est] = {"mae": float(np.mean(err)), "degraded_groups_mean_estimate": float(np.mean(deg)),
                        "healthy_groups_mean_estimate": float(np.mean(healthy))}
    truth_deg = [r["truth"][g] for r in rows for g in r["degraded_group"]]
    doc = {"meta": {"date": time.strftime("%Y-%m-%d"), "cases": len(rows), "seconds": round(time.time() - t0),
                    "command": "python -m benchmarks.health.identifiability"
                               + (" --true-wind" if args.true_wind else ""),
                    "wind": "the simulator's true curves" if args.true_wind else "the voyage's own fit"},
           "summary": summary, "degraded_groups_mean_truth": float(np.mean(truth_deg)), "cases": rows}
    out.write_text(json.dumps(doc, indent=1) + "\n")
    print(json.dumps(summary, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
