"""The ratio of the 99 % quantile to the median of fault-free window residuals, per time into the window: the
figure behind the default's robust envelope (`envelope_median_ratio`), measured on the tuning seeds' fault-free logs.

    python -m benchmarks.fdi.envelope_ratio      # writes benchmarks/results/envelope-ratio.json
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np

from dpfdi_batch.fdi.calibration import calibrate_voyage
from dpfdi_batch.fdi.detection import trailing_bias, window_residuals
from dpfdi_batch.model.windows import valid_starts

from .matrix import matrix
from .run import ROOT, WINDOWS_DEFAULT, load_case

OFFSETS_S = (5.0, 15.0, 30.0, 45.0, 60.0)


def main() -> int:
    config = WINDOWS_DEFAULT  # the windows' default, as when it was measured
    rows = []
    for case in [c for c in matrix("tune") if c.condition["kind"] == "fault_free"]:
        vessel, _, voyage = load_case(case)
        cal = calibrate_voyage(voyage, replace(config, calibration_passes=1))
        S = int(round(config.window_s / voyage.dt)) + 1
        starts = valid_starts(voyage.valid, S, int(round(10.0 / voyage.dt)))
        bias = trailing_bias(cal.err, voyage.valid, starts, int(round(config.bias_memory_s / voyage.dt)))
        r = window_residuals(cal.model, cal.drive, starts, S, config, vessel.length_pp_m, bias)
        idx = [int(round(o / voyage.dt)) for o in OFFSETS_S]
        q99, q50 = np.quantile(r[:, idx], 0.99, axis=0), np.median(r[:, idx], axis=0)
        ratio = {f"{o:g} s": round(float(a / b), 3) for o, a, b in zip(OFFSETS_S, q99, q50, strict=True)}
        rows.append({"case": case.name, "windows": len(starts), "ratio_q99_to_median": ratio})
    ratios = [v for row in rows for v in row["ratio_q99_to_median"].values()]
    out = {"command": "python -m benchmarks.fdi.envelope_ratio", "min": min(ratios), "max": max(ratios),
           "median": float(np.median(ratios)), "logs": rows}
    path = ROOT / "benchmarks" / "results" / "envelope-ratio.json"
    path.write_text(json.dumps(out, indent=1))
    print(json.dumps({k: out[k] for k in ("min", "max", "median")}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
