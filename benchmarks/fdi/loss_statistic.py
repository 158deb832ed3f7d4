"""Tried for issue 11, not adopted: other inputs to the sequential test of a thruster's loss (fdi/glr.py), to find
the 50 % losses it misses. Each variant computes the test's statistic over the whole log and is scored before any
confirmation, on the tuning seeds (every failure and fault-free log, the predegraded ones left out), as the tool
sets its limit: `ratio` times the statistic's median over the log. A false alarm is a fault-free 10-minute block
(none of it from 60 s before an onset to 300 s after an end) whose statistic crosses the limit; a failure at 15 %
load or more is seen when its statistic crosses within 600 s of onset.

- "as the tool runs it": the equation error and each thruster's commanded force as they are.
- "forces smoothed as the accelerations": the equation error's velocities and accelerations are Savitzky-Golay over
  20 s while the commanded forces are raw, so the error carries the command's fast part; here both are smoothed.
- "model corrected on the log": a least-squares fit, on the innovations of the whole log, of each thruster's
  rating error and of the mass and damping diagonals, taken out of the error before the test (a vessel file is a
  few per cent off; its errors move with the commands the test correlates with).
- "a slower second test beside it": the same test with a 300 s memory and a 600 s horizon (10 s grid), its alarms
  added to the default test's, each at its own ratio (scored as the union).

    python -m benchmarks.fdi.loss_statistic      # benchmarks/results/fdi-loss-statistic.json; ~10 min on 2 cores
"""

from __future__ import annotations

import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from datetime import date

import numpy as np

from dpfdi_batch.fdi.calibration import calibrate_voyage
from dpfdi_batch.fdi.detection import EQUATION_SMOOTH_S
from dpfdi_batch.fdi.glr import innovations, loss_evidence
from dpfdi_batch.fdi.methods import DEFAULT
from dpfdi_batch.model.signals import smooth

from .matrix import matrix
from .run import SEVENTH_DEFAULT, load_case, true_failures, write_probe_results

BLOCK_S, SEEN_S, LOAD = 600.0, 600.0, 0.15
RATIOS = (4.0, 5.0, 6.0, 8.0)
SLOW_RATIOS = (6.0, 8.0, 10.0, 12.0)
SLOW = {"memory_s": 300.0, "horizon_s": 600.0, "grid_s": 10.0}
AS_RUN = "as the tool runs it"
SLOW_NAME = "a slower second test beside it"


def corrected_error(err: np.ndarray, forces: np.ndarray, nu_dot: np.ndarray, nu_s: np.ndarray, usable: np.ndarray,
                    c: float) -> np.ndarray:
    """The equation error less a fit of one rating error per thruster (over all three axes) and of the mass and
    damping diagonals, on the innovations of the usable samples, each axis weighed by its robust spread and the
    error clipped at 4 of them (a failure in the log pulls on the fit less)."""
    y = innovations(err, usable, c)[0][usable]
    spread = 1.4826 * np.median(np.abs(y - np.median(y, axis=0)), axis=0)
    w = 1.0 / np.maximum(spread, 1e-9)
    raws = list(forces)
    for a in range(3):
        for src in (nu_dot, nu_s):
            r = np.zeros_like(src)
            r[:, a] = src[:, a]
            raws.append(r)
    X = np.column_stack([(innovations(r, usable, c)[0][usable] * w).reshape(-1) for r in raws])
    yy = (y * w).reshape(-1)
    clip = 4.0 * 1.4826 * np.median(np.abs(yy))
    beta = np.linalg.lstsq(X, np.clip(yy, -clip, clip), rcond=None)[0]
    return err - np.einsum("k,kij->ij", beta, np.stack(raws))


def _case(case) -> dict:
    vessel, sc, voyage = load_case(case)
    cal = calibrate_voyage(voyage, replace(DEFAULT, glr_ratio=0.0))
    dt, t, usable = voyage.dt, voyage.t_s, voyage.valid
    err, forces = cal.err, cal.drive.forces_each()
    nu = cal.drive.x0[:, 3:]
    nu_dot, nu_s = smooth(nu, dt, EQUATION_SMOOTH_S, deriv=1), smooth(nu, dt, EQUATION_SMOOTH_S)
    total = cal.drive.force()
    test = SEVENTH_DEFAULT  # the test as it ran when this was measured (60 s memory)
    c = float(np.exp(-dt / test.glr_memory_s))
    fast = {"memory_s": test.glr_memory_s, "horizon_s": test.glr_horizon_s, "grid_s": test.glr_grid_s}
    variants = {
        AS_RUN: (err, forces, fast),
        "forces smoothed as the accelerations": (err + total - smooth(total, dt, EQUATION_SMOOTH_S),
                                                 np.stack([smooth(f, dt, EQUATION_SMOOTH_S) for f in forces]), fast),
        "model corrected on the log": (corrected_error(err, forces, nu_dot, nu_s, usable, c), forces, fast),
        SLOW_NAME: (err, forces, SLOW),
    }
    fault_free = np.ones(len(t), dtype=bool)
    for f in case.doc["failures"]:
        fault_free &= ~((t >= f["onset_s"] - 60.0) & (t < (f.get("end_s") or np.inf) + 300.0))
    blocks = [m for b0 in np.arange(0.0, t[-1], BLOCK_S)
              if (m := fault_free & (t >= b0) & (t < b0 + BLOCK_S)).sum() > 0.9 * BLOCK_S / dt]
    truth = true_failures(case, vessel, sc, voyage)
    out = {"case": case.name, "variants": {}}
    for name, (e, F, kw) in variants.items():
        s = loss_evidence(e, F, usable, dt, **kw).statistic
        fails = []
        for f, tf in zip(case.doc["failures"], truth, strict=True):
            if f["onset_s"] <= 0.0 or tf.load is None or tf.load < LOAD:
                continue
            after = (t >= f["onset_s"]) & (t < f["onset_s"] + SEEN_S)
            fails.append({"severity": _severity(f.get("effectiveness", 0.0)), "t": (t[after] - f["onset_s"]).tolist(),
                          "s": s[after].tolist()})
        out["variants"][name] = {"median": float(np.median(s[usable])), "blocks": [float(s[m].max()) for m in blocks],
                                 "fails": fails}
    out["hours"] = len(blocks) * BLOCK_S / 3600.0
    return out


def _severity(effectiveness: float) -> str:
    return "total" if effectiveness < 0.1 else "loss50" if effectiveness < 0.6 else "loss30"


def score(cases: list[dict], ratios: dict[str, float]) -> dict:
    """False alarms and detections of the union of the variants in `ratios`, each at ratio x its log median."""
    alarms, seen = 0, {}
    for c in cases:
        runs = {name: c["variants"][name] for name in ratios}
        limits = {name: ratios[name] * run["median"] for name, run in runs.items()}
        blocks = np.array([run["blocks"] for run in runs.values()])  # (V, blocks)
        alarms += int(np.any(blocks > np.array(list(limits.values()))[:, None], axis=0).sum())
        for k, f in enumerate(next(iter(runs.values()))["fails"]):
            first = [np.flatnonzero(np.asarray(run["fails"][k]["s"]) > limits[name]) for name, run in runs.items()]
            delays = [run["fails"][k]["t"][i[0]] for i, run in zip(first, runs.values(), strict=True) if len(i)]
            seen.setdefault(f["severity"], []).append(min(delays) if delays else None)
    hours = sum(c["hours"] for c in cases)
    row = {"variant": " + ".join(f"{n} x{r:g}" for n, r in ratios.items()), "false_alarms": alarms,
           "fault_free_hours": round(hours, 1), "false_alarms_per_hour": round(alarms / hours, 4)}
    for sev in ("total", "loss50", "loss30"):
        got = [d for d in seen.get(sev, []) if d is not None]
        row[f"{sev}_seen"] = f"{len(got)}/{len(seen.get(sev, []))}"
        row[f"{sev}_median_delay_s"] = round(float(np.median(got)), 1) if got else None
    return row


def main() -> int:
    t0 = time.time()
    wanted = [c for c in matrix("tune") if c.condition["kind"] != "predegraded"]
    with ProcessPoolExecutor(2) as pool:
        cases = list(pool.map(_case, wanted))
    rows = [score(cases, {name: r}) for name in cases[0]["variants"] if name != SLOW_NAME for r in RATIOS]
    rows += [score(cases, {AS_RUN: r, SLOW_NAME: q}) for r in (6.0, 8.0) for q in SLOW_RATIOS]
    out = {"command": "python -m benchmarks.fdi.loss_statistic", "date": date.today().isoformat(),
           "logs": len(cases), "seconds": round(time.time() - t0), "rows": rows}
    return write_probe_results("fdi-loss-statistic.json", out)


if __name__ == "__main__":
    raise SystemExit(main())
