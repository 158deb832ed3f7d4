"""A probe for issue 34, not a method: does the envelope of the wave-frequency motion in the logged pose predict the
slow wave drift that the healthy model cannot explain? Second-order drift goes with the square of the wave
envelope (Newman), and a hull's first-order motion follows the same waves, so the low-passed square of the motion's
wave-frequency part is a candidate regressor of the drift that a log carries with it.

On each fault-free log of the outside tuning seeds (MCSimPython's hulls: first- and second-order loads from one
wave realisation, their phases consistent since 2026-12-25, see benchmarks/outside/sim.py) and of the project
simulator's seas subset for contrast (its drift and its wave motion are drawn apart, so no such link is expected
there): the equation error of the default's calibration (the force the healthy model leaves, N and N m), its slow
part (a mean over `SLOW_S`), is the drift to explain. The regressors are the method's own
(`dpfdi_batch.model.wavedrift.envelope_regressors`: the body velocities' wave-frequency parts squared and
cross-multiplied, trailing means over `SLOW_S`, now and `LAGS_S` earlier); the fit is its `fit_wave_drift` on the
first half of the log, scored on the second: R^2 per axis (surge, sway, yaw), 1 a perfect prediction, 0 no better
than the mean.

    python -m benchmarks.fdi.drift_envelope     # benchmarks/results/fdi-drift-envelope-phase.json
"""

from __future__ import annotations

import time
from datetime import date

import numpy as np

from dpfdi_batch.fdi.calibration import calibrate_voyage
from dpfdi_batch.fdi.methods import DEFAULT
from dpfdi_batch.model.signals import moving_average
from dpfdi_batch.model.wavedrift import LAGS_S, SLOW_S, WAVE_S, envelope_regressors, fit_wave_drift

from .matrix import matrix
from .run import load_case, provenance, write_probe_results

AXES = ("surge", "sway", "yaw")
RESULTS = "fdi-drift-envelope-phase.json"  # fdi-drift-envelope.json: the run before the outside drift's phase fix


def probe(case) -> dict:
    _, _, voyage = load_case(case)
    cal = calibrate_voyage(voyage, DEFAULT)
    ok = voyage.valid & np.all(np.isfinite(cal.err), axis=1)
    X = envelope_regressors(voyage.nu, voyage.dt)
    first = np.arange(len(ok)) < len(ok) // 2
    fit = fit_wave_drift(cal.err, X, ok & first, ok & ~first, voyage.dt, min_r2=-np.inf)
    slow = moving_average(np.where(ok[:, None], cal.err, 0.0), max(1, int(round(SLOW_S / voyage.dt))))[ok]
    return {"case": case.name, "vessel": case.vessel, "sea": case.condition.get("sea"),
            "hours": voyage.duration_s / 3600,
            **{f"drift_std_{a}": float(slow[:, i].std()) for i, a in enumerate(AXES)},
            **{f"r2_{a}": float(fit.r2[i]) for i, a in enumerate(AXES)}}


def main() -> int:
    made_with = provenance({DEFAULT.name: DEFAULT})  # the code as it is when the run starts
    t0 = time.time()
    cases = [c for subset in ("outside-tune", "tune-seas") for c in matrix(subset)
             if c.condition.get("kind") == "fault_free" or "faultfree" in c.name]
    rows = [probe(c) for c in cases]
    doc = {"meta": {"date": date.today().isoformat(), "command": "python -m benchmarks.fdi.drift_envelope",
                    "cases": len(rows), "seconds": round(time.time() - t0), "slow_s": SLOW_S, "wave_s": WAVE_S,
                    "lags_s": list(LAGS_S),
                    **made_with},
           "rows": rows}
    return write_probe_results(RESULTS, doc)


if __name__ == "__main__":
    raise SystemExit(main())
