"""Does the capability plot say where the vessel drifts off? Issue 38's check, on the project's simulator.

    python -m benchmarks.capability.drift_off [--jobs 2]

For each vessel (OSV-83, PSV-5): a fault-free hour is simulated with a hull off its vessel file (mass x 1.05,
damping x 0.9, wind areas x 1.1, wind curves departing from Blendermann's form, the controller's wind feed-forward
from his table row), a 0.4 m/s current and a wind that wanders over 120 deg, and analysed as any log is: the tool
fits its wind curves and learns the current, and its capability plot predicts, for the worst single failure it
names, the highest wind speed held from each direction. Then, for every 20 deg where the prediction is below
MAX_SPEED_MPS, the same simulated vessel with that thruster lost from the start faces a steady wind (5 % gusts)
from that direction, raised by bisection until she drifts off: the position more than 5 m or the heading more than
5 deg off the setpoint over the run's last 120 s. Twice: with a DP whose allocation deselects the lost thruster and
gives a saturated thruster's share to the others (`redistributed`: what the prediction assumes, every thruster
used to its rating), and with the simulator's default DP (`grouped`: a group's thrusters share one demand, so a
main pair gives no yaw moment of its own, and the lost thruster is still commanded), which shows how far a
simpler allocation falls short of the plot. The results
(benchmarks/results/capability-drift-off.json) give each direction's predicted and measured speeds, their ratio,
and whether a wind at 0.8x reserve drifts her off and one at 1.3x does not. Nothing here is tuned: the seeds are
the first ones tried, and the tool's capability code has no parameter fitted to these runs.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "benchmarks" / "results" / "capability-drift-off.json"
VESSELS = ("osv83", "psv5")
SEEDS = {"osv83": 3801, "psv5": 3802}
STEP_DEG = 20.0
MAX_SPEED_MPS = 40.0  # directions predicted to hold more are beyond any working weather: not simulated
MIN_SPEED_MPS = 1.0  # below, the prediction is that she cannot hold even the current and drift: checked at 1 m/s
CASES, MIN_DIRECTIONS = 1, 8  # per vessel, failures whose plot holds a wind (MIN..MAX) from this many directions
OFF_M, OFF_DEG, HOLD_S = 5.0, 5.0, 120.0  # drift-off: off by more than this over the run's last HOLD_S
RUN_S, WARMUP_S = 900.0, 300.0
LOW, HIGH = 0.25, 4.0  # the bisection's range, times the prediction
BISECTIONS = 9  # on log speed: to 1.1 % of the prediction
ALLOCATIONS = ("redistributed", "grouped")
AGREEMENT = 0.15  # issue 38: drift-off speed and prediction within 15 %
TRUTH = dict(mass_factor=1.05, damping_factor=0.9, wind_area_factor=1.1, wind_departure=(0.06, -0.05, 0.015),
             feedforward="table", current_speed_mps=0.4, current_to_deg=110.0)


def calibration_scenario(vessel_ref: str):
    from dpfdi_batch.simulator.scenario import Scenario

    return Scenario(name=f"capability-calibration-{vessel_ref}", duration_s=3600.0, seed=SEEDS[vessel_ref],
                    vessel=vessel_ref, warmup_s=300.0, wind_speed_mps=11.0, wind_from_deg=30.0,
                    wind_wander_deg=60.0, wind_wander_time_constant_s=500.0, **TRUTH)


def predict(vessel_ref: str, work: Path) -> list[dict]:
    """Simulate and analyse the calibration hour; each case to check with its predicted speeds: the plot's worst
    single failure, and, while fewer than CASES hold a wind from MIN_DIRECTIONS directions, the next worst."""
    from dpfdi_batch.fdi.reserve import turning_azimuths, wind_reach
    from dpfdi_batch.model.capability import single_failures
    from dpfdi_batch.runner import analyze_file
    from dpfdi_batch.simulator import resolve_vessel, write_simulated_log

    vessel, text = resolve_vessel(vessel_ref)
    scenario = calibration_scenario(vessel_ref)
    log = work / f"{scenario.name}.mcap"
    write_simulated_log(scenario, json.dumps(TRUTH), vessel, text, log)
    analysis = analyze_file(log, work / "out", report=False, annotated=False).analysis
    r = analysis.reserve
    deg = np.arange(0.0, 360.0, STEP_DEG)
    failures = single_failures(vessel, turning=turning_azimuths(analysis))
    reach = {name: wind_reach(analysis.model, cap, r.drift_n, deg) for name, cap in failures.items()}
    order = [r.worst_case, *sorted((n for n in reach if n != r.worst_case), key=lambda n: reach[n].mean())]
    cases, usable = [], 0
    for name in order:
        in_range = int(((reach[name] >= MIN_SPEED_MPS) & (reach[name] <= MAX_SPEED_MPS)).sum())
        if cases and (usable >= CASES or in_range < MIN_DIRECTIONS):
            continue
        usable += in_range >= MIN_DIRECTIONS
        cases.append({"vessel": vessel.name, "vessel_ref": vessel_ref, "lost": name,
                      "worst_case": name == r.worst_case, "drift_n": [round(float(x), 1) for x in r.drift_n],
                      "episodes": len(analysis.episodes),
                      "directions": [{"from_deg": float(d), "predicted_mps": round(float(v), 2)}
                                     for d, v in zip(deg, reach[name], strict=True)]})
    return cases


def drifts_off(vessel_ref: str, lost: str, from_deg: float, speed: float, allocation: str) -> bool:
    """Whether the simulated vessel with `lost` gone drifts off in a steady wind of `speed` from `from_deg`."""
    from dpfdi_batch.simulator import resolve_vessel
    from dpfdi_batch.simulator.run import simulate_run
    from dpfdi_batch.simulator.scenario import Failure

    vessel, _ = resolve_vessel(vessel_ref)
    scenario = replace(calibration_scenario(vessel_ref), name="drift-off", duration_s=RUN_S, warmup_s=WARMUP_S,
                       wind_speed_mps=speed, wind_from_deg=from_deg, wind_wander_deg=0.0, gust_intensity=0.05,
                       failures=(Failure(lost, 0.0, 0.0),), allocation=allocation)
    sim = simulate_run(scenario, vessel)
    last = sim.t >= sim.t[-1] - HOLD_S
    off = np.hypot(*(sim.eta[last, :2] - sim.setpoint[last, :2]).T)
    heading = np.rad2deg(np.abs(np.angle(np.exp(1j * (sim.eta[last, 2] - sim.setpoint[last, 2])))))
    return bool((off > OFF_M).all() or (heading > OFF_DEG).all())


def measure(vessel_ref: str, lost: str, from_deg: float, predicted: float, allocation: str) -> dict:
    """The drift-off speed by bisection on log speed between LOW and HIGH times the prediction, and whether a
    wind at 0.8x reserve drifts her off and one at 1.3x does not."""
    def off(speed: float) -> bool:
        return drifts_off(vessel_ref, lost, from_deg, speed, allocation)

    if predicted < MIN_SPEED_MPS:  # the plot says she cannot hold the current and drift alone
        return {"measured_mps": None, "cannot_hold": True, "agrees": off(MIN_SPEED_MPS),
                "note": "predicted unable to hold even without wind; the simulation " + (
                    "drifts off at 1 m/s too" if off(MIN_SPEED_MPS) else "holds at 1 m/s")}
    lo, hi = LOW * predicted, HIGH * predicted
    if off(lo) or not off(hi):
        return {"measured_mps": None, "note": f"drifts off at {LOW:g}x the prediction" if off(lo)
                else f"holds at {HIGH:g}x the prediction"}
    for _ in range(BISECTIONS):
        mid = float(np.sqrt(lo * hi))
        lo, hi = (lo, mid) if off(mid) else (mid, hi)
    measured = float(np.sqrt(lo * hi))
    # reserve 0.8 is a load 1 / 0.8 of the one held: a wind 1 / sqrt(0.8) of the predicted speed (drift aside)
    return {"measured_mps": round(measured, 2), "bracket_mps": [round(lo, 2), round(hi, 2)],
            "ratio": round(measured / predicted, 3), "drifts_off_at_0.8": off(predicted / np.sqrt(0.8)),
            "holds_at_1.3": not off(predicted / np.sqrt(1.3))}


def _measure_row(args) -> dict:
    vessel_ref, lost, row, allocation = args
    return {**row, **measure(vessel_ref, lost, row["from_deg"], row["predicted_mps"], allocation)}


def summary(runs: list[dict], allocation: str) -> dict:
    """Over every vessel's directions measured with `allocation`: how many agree within AGREEMENT, the ratios,
    and the two reserve checks."""
    rows = [r for run in runs for r in run["by_allocation"][allocation] if r.get("measured_mps") is not None]
    within = [abs(r["ratio"] - 1.0) <= AGREEMENT for r in rows]
    return {"directions": len(rows), "within_15_percent": int(sum(within)),
            "ratio_median": round(float(np.median([r["ratio"] for r in rows])), 3) if rows else None,
            "ratio_range": [min(r["ratio"] for r in rows), max(r["ratio"] for r in rows)] if rows else None,
            "cannot_hold_agrees": [sum(1 for run in runs for r in run["by_allocation"][allocation]
                                       if r.get("cannot_hold") and r["agrees"]),
                                   sum(1 for run in runs for r in run["by_allocation"][allocation]
                                       if r.get("cannot_hold"))],
            "not_bracketed": sum(1 for run in runs for r in run["by_allocation"][allocation]
                                 if r.get("measured_mps") is None and not r.get("cannot_hold")),
            "vessels": sorted({run["vessel"] for run in runs for r in run["by_allocation"][allocation]
                               if r.get("measured_mps") is not None}),
            "drifts_off_at_0.8": int(sum(r["drifts_off_at_0.8"] for r in rows)),
            "holds_at_1.3": int(sum(r["holds_at_1.3"] for r in rows))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--results", type=Path, default=RESULTS)
    args = ap.parse_args(argv)
    t0 = time.time()
    runs = []
    with tempfile.TemporaryDirectory() as tmp, ProcessPoolExecutor(
            max_workers=args.jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
        for ref in VESSELS:
            for run in predict(ref, Path(tmp)):
                rows = [r for r in run["directions"] if r["predicted_mps"] <= MAX_SPEED_MPS]
                run["by_allocation"] = {a: list(pool.map(_measure_row, [(ref, run["lost"], r, a) for r in rows]))
                                        for a in ALLOCATIONS}
                runs.append(run)
                print(f"{ref}: {run['lost']} lost, {len(rows)} directions", file=sys.stderr)
    from benchmarks.fdi.run import provenance

    doc = {"meta": {"date": time.strftime("%Y-%m-%d"), "seconds": round(time.time() - t0),
                    "command": "python -m benchmarks.capability.drift_off", **provenance({})},
           "criteria": {"off_m": OFF_M, "off_deg": OFF_DEG, "hold_s": HOLD_S, "run_s": RUN_S,
                        "agreement": AGREEMENT, "max_speed_mps": MAX_SPEED_MPS, "min_speed_mps": MIN_SPEED_MPS,
                        "range": [LOW, HIGH],
                        "truth": TRUTH},
           "summary": {a: summary(runs, a) for a in ALLOCATIONS}, "runs": runs}
    args.results.write_text(json.dumps(doc, indent=1) + "\n")
    print(json.dumps(doc["summary"]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
