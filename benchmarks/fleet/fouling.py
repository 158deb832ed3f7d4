"""Health trending across voyages: simulated months of nightly logs of one vessel, with a tunnel thruster (bow1)
fouling from 100 % to 70 % over 30 voyages, and the same months (same weather, same hull) without fouling.

    python -m benchmarks.fleet.fouling                   # 1 h nights; results/fleet-fouling.json
    python -m benchmarks.fleet.fouling --hours 2 --results benchmarks/results/fleet-fouling-2h.json

Per month, as `batch --wind-store` on a fresh store does it: the baseline is the first voyage whose wind fit is
good; every voyage's groups are measured against it (baseline.baseline_health) and the trend test of
fleet.health runs on the 30 voyages. Scored: the bow group flagged in a fouling month (right), any group flagged
in a clean month (false flag), any other group flagged in a fouling month (wrong group). Seeds 7 to 10 were
looked at while the estimator and the rule were designed (a joint estimate of all groups was tried there first,
and 11 and 12 were seen with it); the report seeds 13 to 16 were not looked at before this run.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
TUNE_SEEDS, REPORT_SEEDS = (7, 8, 9, 10), (13, 14, 15, 16)
THRUSTER = "bow1"


def simulate_month(docs: list[dict], folder: Path) -> list[Path]:
    """The month's logs in `folder`, each simulated unless already there."""
    from dpfdi_batch.simulator import parse_scenario, resolve_vessel, write_simulated_log

    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for doc in docs:
        path = folder / f"{doc['scenario']['name']}.mcap"
        if not path.exists():
            vessel, text = resolve_vessel(doc["scenario"]["vessel"])
            write_simulated_log(parse_scenario(doc, doc["scenario"]["name"]), json.dumps(doc), vessel, text, path)
        paths.append(path)
    return paths


def measure_month(paths: list[Path], vessel):
    """Every voyage measured against the first one with a good wind fit, as `batch --wind-store` on a fresh store
    does: (the voyages, their BaselineHealth, the index of the baseline voyage, the history frame)."""
    from dpfdi_batch.fdi.baseline import baseline_health
    from dpfdi_batch.fdi.calibration import calibrate_voyage
    from dpfdi_batch.fdi.detection import make_drive
    from dpfdi_batch.fdi.methods import DEFAULT
    from dpfdi_batch.fleet.health import history_rows, merge_history
    from dpfdi_batch.ingest.voyage import build_voyage
    from dpfdi_batch.logio.reader import read_log
    from dpfdi_batch.model.dynamics import Model
    from dpfdi_batch.model.windstore import is_good
    from dpfdi_batch.report.summary import baseline_record

    voyages = [build_voyage(read_log(p), vessel) for p in paths]
    base, cal = next(((k, c) for k, v in enumerate(voyages) if (c := calibrate_voyage(v, DEFAULT)).fit is not None
                      and is_good(c.fit, c.validation, DEFAULT.wind)[0]), (None, None))
    if cal is None:
        raise SystemExit(f"{paths[0].parent}: no voyage with a good wind fit to be the baseline")
    model = Model.of(vessel, cal.fit.curve_)
    healths, rows = [], []
    for p, v in zip(paths, voyages, strict=True):
        drive = make_drive(v.t_s, v.eta, v.nu, v.thrust, v.wind_ne, vessel.T, v.dt, DEFAULT.init, v.thrust_columns)
        h = baseline_health(model, drive, v.valid, vessel)
        healths.append(h)
        rows += history_rows(vessel.name, p.name, v.start_ns, v.duration_s,
                             baseline_record(h, {"voyage": paths[base].name}), "")
    return voyages, healths, base, merge_history(None, rows)


def _month(args) -> dict:
    seed, fouling, hours, data, rule = args
    from dpfdi_batch.fleet.health import trends
    from dpfdi_batch.simulator import resolve_vessel
    from dpfdi_batch.simulator.month import month_scenarios

    vessel, _ = resolve_vessel("osv83")
    docs = month_scenarios(seed, hours=hours, thruster=THRUSTER if fouling else None)
    paths = simulate_month(docs, Path(data) / f"month-s{seed}-{'fouling' if fouling else 'clean'}-{hours:g}h")
    _, healths, base, history = measure_month(paths, vessel)
    per_voyage = []
    for k, (h, doc) in enumerate(zip(healths, docs, strict=True)):
        truth = np.array(doc["truth"]["thrust_factors"], dtype=float)
        for f in doc["failures"]:
            truth[vessel.names.index(f["thruster"])] *= f["effectiveness"]
        per_voyage.append({"voyage": k, "estimate": {g: None if not np.isfinite(e) else round(float(e), 4)
                                                     for g, e in zip(h.groups, h.effectiveness, strict=True)},
                           "truth": {g: round(float(truth[list(vessel.names.index(n) for n in m)].mean()), 4)
                                     for g, m in zip(h.groups, h.members, strict=True)}})
    tr = trends(history, rule)
    # the truth relative to the baseline voyage, as the estimate is
    t0 = per_voyage[base]["truth"]
    for r in per_voyage:
        r["truth_relative"] = {g: round(r["truth"][g] / t0[g], 4) for g in r["truth"]}
    return {"seed": seed, "fouling": fouling, "baseline_voyage": base,
            "trends": [{"group": t.group, "voyages": t.voyages, "p_value": t.p_value, "decline": t.decline,
                        "flagged": t.flagged} for t in tr],
            "flagged": sorted(t.group for t in tr if t.flagged), "voyages": per_voyage}


def _score(months: list[dict]) -> dict:
    foul = [m for m in months if m["fouling"]]
    clean = [m for m in months if not m["fouling"]]
    bow_err = [abs(r["estimate"]["bow"] - r["truth_relative"]["bow"]) for m in months for r in m["voyages"]
               if r["estimate"].get("bow") is not None]
    other_err = [abs(r["estimate"][g] - r["truth_relative"][g]) for m in months for r in m["voyages"]
                 for g in r["estimate"] if g != "bow" and r["estimate"][g] is not None]
    return {"fouling_months": len(foul), "fouling_flagged": sum("bow" in m["flagged"] for m in foul),
            "wrong_group_flagged": sum(any(g != "bow" for g in m["flagged"]) for m in foul),
            "clean_months": len(clean), "clean_false_flags": sum(bool(m["flagged"]) for m in clean),
            "bow_estimate_mae": round(float(np.mean(bow_err)), 4) if bow_err else None,
            "other_groups_estimate_mae": round(float(np.mean(other_err)), 4) if other_err else None}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--hours", type=float, default=1.0, help="length of each nightly log")
    ap.add_argument("--data", type=Path, default=ROOT / "benchmarks" / "data" / "fleet")
    ap.add_argument("--results", type=Path, default=ROOT / "benchmarks" / "results" / "fleet-fouling.json")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--report-seeds", type=int, nargs="+", default=list(REPORT_SEEDS))
    args = ap.parse_args(argv)
    from dpfdi_batch.fleet.health import DEFAULT_RULE as rule

    report_seeds = tuple(args.report_seeds)
    t0 = time.time()
    tasks = [(s, f, args.hours, str(args.data), rule) for s in (*TUNE_SEEDS, *report_seeds) for f in (True, False)]
    with ProcessPoolExecutor(args.workers) as pool:
        months = list(pool.map(_month, tasks))
    for m in months:
        print(m["seed"], "fouling" if m["fouling"] else "clean", m["flagged"], flush=True)
    doc = {"meta": {"date": time.strftime("%Y-%m-%d"), "seconds": round(time.time() - t0),
                    "command": " ".join(["python -m benchmarks.fleet.fouling",
                                         *(argv if argv is not None else sys.argv[1:])]),
                    "hours_per_voyage": args.hours, "voyages_per_month": 30, "fouling": f"{THRUSTER} 1.0 to 0.7",
                    "rule": rule.text(), "tune_seeds": TUNE_SEEDS, "report_seeds": report_seeds},
           "tune": _score([m for m in months if m["seed"] in TUNE_SEEDS]),
           "report": _score([m for m in months if m["seed"] in report_seeds]), "months": months}
    args.results.write_text(json.dumps(doc, indent=1) + "\n")
    print(json.dumps({"tune": doc["tune"], "report": doc["report"]}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
