"""A probe for issue 34, not a method: does the envelope of the wave-frequency motion in the logged pose predict the
slow wave drift that the healthy model cannot explain? Second-order drift goes with the square of the wave
envelope (Newman), and a hull's first-order motion follows the same waves, so the low-passed square of the motion's
wave-frequency part is a candidate regressor of the drift that a log carries with it.

On each fault-free log of the outside tuning seeds (MCSimPython's hulls: first- and second-order loads from one
wave realisation), and of the project simulator's seas subset for contrast (its drift and its wave motion are drawn
apart, so no such link is expected there): the equation error of the default's calibration (the force the healthy
model leaves, N and N m), low-passed over `SLOW_S` and less its mean, is the drift to explain. The regressors are the
body velocities' wave-frequency parts (the velocity less its `WAVE_S` moving average), squared and cross-multiplied
(u^2, v^2, r^2, u v, u r, v r), low-passed over `SLOW_S`. Least squares on the first half of the log, scored on the
second: R^2 per axis (surge, sway, yaw), 1 a perfect prediction, 0 no better than the mean.

    python -m benchmarks.fdi.drift_envelope     # benchmarks/results/fdi-drift-envelope.json
"""

from __future__ import annotations

import time
from datetime import date

import numpy as np

from dpfdi_batch.fdi.calibration import calibrate_voyage
from dpfdi_batch.fdi.methods import DEFAULT
from dpfdi_batch.model.signals import moving_average

from .matrix import matrix
from .run import load_case, provenance, write_probe_results

SLOW_S = 60.0  # what counts as slow: the drift's groups last minutes
WAVE_S = 20.0  # what counts as wave frequency: periods shorter than this
AXES = ("surge", "sway", "yaw")


def envelope_regressors(nu: np.ndarray, dt: float) -> np.ndarray:
    """(n, 6) the low-passed products of the velocities' wave-frequency parts: u^2, v^2, r^2, u v, u r, v r."""
    wave = nu - moving_average(nu, max(1, int(round(WAVE_S / dt))))
    pairs = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)]
    prod = np.column_stack([wave[:, a] * wave[:, b] for a, b in pairs])
    return moving_average(prod, max(1, int(round(SLOW_S / dt))))


def held_out_r2(y: np.ndarray, X: np.ndarray) -> float:
    """R^2 on the second half of a least-squares fit (with a constant) on the first half."""
    half = len(y) // 2
    A = np.column_stack([np.ones(len(X)), X])
    scale = np.maximum(np.abs(A[:half]).max(axis=0), 1e-30)
    coef = np.linalg.lstsq(A[:half] / scale, y[:half], rcond=None)[0] / scale
    rest = y[half:] - A[half:] @ coef
    return float(1.0 - np.sum(rest**2) / max(np.sum((y[half:] - y[half:].mean()) ** 2), 1e-30))


def probe(case) -> dict:
    _, _, voyage = load_case(case)
    cal = calibrate_voyage(voyage, DEFAULT)
    ok = voyage.valid & np.all(np.isfinite(cal.err), axis=1)
    err = np.where(ok[:, None], cal.err, 0.0)
    slow = moving_average(err, max(1, int(round(SLOW_S / voyage.dt))))[ok]
    slow = slow - slow.mean(axis=0)
    X = envelope_regressors(np.nan_to_num(voyage.nu), voyage.dt)[ok]
    return {"case": case.name, "vessel": case.vessel, "sea": case.condition.get("sea"),
            "hours": voyage.duration_s / 3600,
            **{f"drift_std_{a}": float(slow[:, i].std()) for i, a in enumerate(AXES)},
            **{f"r2_{a}": held_out_r2(slow[:, i], X) for i, a in enumerate(AXES)}}


def main() -> int:
    made_with = provenance({DEFAULT.name: DEFAULT})  # the code as it is when the run starts
    t0 = time.time()
    cases = [c for subset in ("outside-tune", "tune-seas") for c in matrix(subset)
             if c.condition.get("kind") == "fault_free" or "faultfree" in c.name]
    rows = [probe(c) for c in cases]
    doc = {"meta": {"date": date.today().isoformat(), "command": "python -m benchmarks.fdi.drift_envelope",
                    "cases": len(rows), "seconds": round(time.time() - t0), "slow_s": SLOW_S, "wave_s": WAVE_S,
                    **made_with},
           "rows": rows}
    return write_probe_results("fdi-drift-envelope.json", doc)


if __name__ == "__main__":
    raise SystemExit(main())
