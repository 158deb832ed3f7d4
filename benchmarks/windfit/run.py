"""Wind fit benchmark: how close the fitted curves come to the simulator's truth, and how well the model
predicts the held-back span, for each way of fitting, on the FDI matrix's logs (their calibration spans are
fault-free).

    python -m benchmarks.windfit.run            # OSV-83 logs of the full FDI matrix, seed 1

Needs the logs of `benchmarks.fdi.run --subset full` (regenerated here when missing). Writes
docs/benchmarks/windfit.md and benchmarks/results/windfit.json.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import replace
from pathlib import Path

import numpy as np

from dpfdi_batch.fdi.analysis import analyze_voyage
from dpfdi_batch.fdi.methods import DEFAULT
from dpfdi_batch.ingest import build_voyage
from dpfdi_batch.logio import read_log
from dpfdi_batch.model.windcoef import Blendermann
from dpfdi_batch.model.windfit import WindFitConfig
from dpfdi_batch.simulator import parse_scenario, resolve_vessel

from ..fdi.matrix import matrix
from ..fdi.run import ROOT, case_log

_FIT = replace(DEFAULT, untrusted_fit="use")  # the model takes the fit, flagged or not: the fit is what is measured
VARIANTS = {
    "fit with bias force (the default's fit)": replace(_FIT, name="fit with bias"),
    "fit without bias (paper's assumption)": replace(_FIT, name="fit without bias", wind=WindFitConfig(bias=False)),
    "fit with bias, 60 s averaging": replace(_FIT, name="fit with bias, 60 s",
                                             wind=WindFitConfig(bias=True, average_s=60.0)),
    "Blendermann-form fit with bias": replace(_FIT, name="Blendermann form",
                                              wind=WindFitConfig(bias=True, form="blendermann")),
    "Blendermann-form fit without bias": replace(_FIT, name="Blendermann form, no bias",
                                                 wind=WindFitConfig(bias=False, form="blendermann")),
}


def run_case(case, data_dir: Path) -> list[dict]:
    path = case_log(case, data_dir)
    vessel, _ = resolve_vessel(case.vessel)
    voyage = build_voyage(read_log(path), vessel)
    truth = parse_scenario(case.doc, case.name).wind_curve(vessel.frontal_area_m2, vessel.lateral_area_m2)
    prior = Blendermann(frontal_area_m2=vessel.frontal_area_m2, lateral_area_m2=vessel.lateral_area_m2)
    peak = np.abs(truth(np.linspace(-np.pi, np.pi, 721))).max(axis=0)
    rows = []
    for name, cfg in VARIANTS.items():
        a = analyze_voyage(voyage, cfg)
        lo, hi = a.fit.gamma_range_deg_
        g = np.deg2rad(np.linspace(lo, hi, 50))
        err = np.sqrt(np.mean((a.fit.curve_(g) - truth(g)) ** 2, axis=0)) / peak
        err_prior = np.sqrt(np.mean((prior(g) - truth(g)) ** 2, axis=0)) / peak
        z = np.mean(np.abs(a.fit.curve_(g) - truth(g)) / a.fit.coefficient_std(g), axis=0)
        rows.append({"case": case.name, "sea": case.condition["sea"], "variant": name, "coverage_deg": hi - lo,
                     "error": err.tolist(), "prior_error": err_prior.tolist(), "z": z.tolist(),
                     "position_rms_m": a.validation.position_rms_m, "heading_rms_deg": a.validation.heading_rms_deg})
    for name, curve in (("no fit: the prior (Blendermann row)", prior), ("no fit: the true curves", truth)):
        a = analyze_voyage(voyage, replace(DEFAULT, wind_model="true"), curve)
        rows.append({"case": case.name, "sea": case.condition["sea"], "variant": name, "coverage_deg": None,
                     "error": None, "prior_error": None, "z": None,
                     "position_rms_m": a.validation.position_rms_m, "heading_rms_deg": a.validation.heading_rms_deg})
    return rows


def table(rows: list[dict]) -> list[str]:
    out = ["| sea | variant | logs | C_X error | C_Y error | C_N error | prior's error C_X / C_Y / C_N | "
           "mean abs z C_X / C_Y / C_N | validation position RMS m | heading RMS deg |", "|" + "---|" * 10]
    for sea in ("calm", "current"):
        for name in [*VARIANTS, "no fit: the prior (Blendermann row)", "no fit: the true curves"]:
            rs = [r for r in rows if r["sea"] == sea and r["variant"] == name]
            if not rs:
                continue
            pos = np.median([r["position_rms_m"] for r in rs])
            hdg = np.median([r["heading_rms_deg"] for r in rs])
            if rs[0]["error"] is None:
                out.append(f"| {sea} | {name} | {len(rs)} | - | - | - | - | - | {pos:.2f} | {hdg:.2f} |")
                continue
            e = np.median([r["error"] for r in rs], axis=0)
            ep = np.median([r["prior_error"] for r in rs], axis=0)
            z = np.median([r["z"] for r in rs], axis=0)
            out.append(f"| {sea} | {name} | {len(rs)} | {e[0]:.3f} | {e[1]:.3f} | {e[2]:.3f} | "
                       f"{ep[0]:.3f} / {ep[1]:.3f} / {ep[2]:.3f} | {z[0]:.2f} / {z[1]:.2f} / {z[2]:.2f} | "
                       f"{pos:.2f} | {hdg:.2f} |")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--data", type=Path, default=ROOT / "benchmarks" / "data" / "fdi")
    args = ap.parse_args(argv)
    cases = [c for c in matrix("full") if c.vessel == "osv83" and c.condition["kind"] in ("single", "fault_free")
             and c.name.endswith("-s1")]
    t0 = time.time()
    rows: list[dict] = []
    with ProcessPoolExecutor(max_workers=args.jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = [pool.submit(run_case, c, args.data) for c in cases]
        for i, fut in enumerate(as_completed(futures), 1):
            rows += fut.result()
            print(f"\r[{i}/{len(cases)}]", end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)
    (ROOT / "benchmarks" / "results").mkdir(parents=True, exist_ok=True)
    (ROOT / "benchmarks" / "results" / "windfit.json").write_text(json.dumps(rows, indent=1))
    md = ["# Wind fit benchmark", "", "Command: `python -m benchmarks.windfit.run`  ",
          f"Date: {time.strftime('%Y-%m-%d')}; {len(cases)} logs; {time.time() - t0:.0f} s on this machine.", "",
          "Errors: RMS over the covered angle range of fitted minus true coefficient, as a fraction of the "
          "coefficient's peak; medians over logs. z: error over the stated standard error (honest if about 1 or "
          "less). Validation: model vs measurement at the end of each 120 s window of the held-back span.", "",
          *table(rows)]
    (ROOT / "docs" / "benchmarks").mkdir(parents=True, exist_ok=True)
    (ROOT / "docs" / "benchmarks" / "windfit.md").write_text("\n".join(md) + "\n")
    print("\n".join(md))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
