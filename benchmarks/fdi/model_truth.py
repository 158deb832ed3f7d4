"""How much of the fault-free residual is the vessel file's error, and how much the wind fit's? The default's window
ratio on the tuning logs with the model handed the simulator's truth (an ablation, never the method: a real vessel
file is never exact): its hull (M, D), each thruster's delivered share of its command, the true wind curves, or all.
Scored as `force_signature` scores: detection of total and 50 % losses at 15 % load or more within 120 s of onset
against fault-free excursions, before any confirmation, at the same ratio levels.

    python -m benchmarks.fdi.model_truth            # benchmarks/results/fdi-model-truth.json; ~6 min on 2 cores
    python -m benchmarks.fdi.model_truth --fourier  # the same with the Fourier-form wind fit (the default until
                                                    # 2026-12-15): fdi-model-truth-fourier.json
"""

from __future__ import annotations

import sys
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace

from dpfdi_batch.fdi.analysis import analyze_voyage
from dpfdi_batch.ingest.voyage import thrust_column

from .force_signature import RATIO_LEVELS, score_series
from .matrix import matrix
from .run import WINDOWS_DEFAULT, load_case, true_failures, write_probe_results

MODES = ("vessel file, fitted wind", "true hull, fitted wind", "true thrusters, fitted wind",
         "vessel file, true wind curves", "all true")


@dataclass(frozen=True)
class _Scaled:
    """A wind curve times a factor (the truth's wind-area factor on the file's areas)."""

    curve: object
    factor: float

    def __call__(self, gamma):
        return self.curve(gamma) * self.factor


def _voyage_with_truth(voyage, truth: dict, hull: bool, thrusters: bool):
    """The voyage with its vessel's M and D, or its thrust commands, scaled to the scenario's truth (the truth's
    wind-area factor goes with the true curves, `_Scaled`)."""
    vessel = voyage.vessel
    if hull:
        vessel = replace(vessel, M=vessel.M * truth["mass_factor"], D=vessel.D * truth["damping_factor"])
    frame = voyage.frame
    if thrusters:  # delivered = factor x command: the model, driven by the commands, is told so
        frame = frame.with_columns([frame[thrust_column(nm)] * f for nm, f in zip(vessel.names,
                                                                                   truth["thrust_factors"],
                                                                                   strict=True)])
    return replace(voyage, vessel=vessel, frame=frame)


def _case(args) -> dict:
    case, form = args
    vessel, sc, voyage = load_case(case)
    truth = case.doc["truth"]
    curve = _Scaled(sc.wind_curve(vessel.frontal_area_m2, vessel.lateral_area_m2), truth["wind_area_factor"])
    default = WINDOWS_DEFAULT  # the windows' default, as when it was measured
    fitted = default if form is None else replace(default, wind=replace(default.wind, form=form))
    true_wind = replace(fitted, wind_model="true")
    runs = {MODES[0]: (voyage, fitted, None),
            MODES[1]: (_voyage_with_truth(voyage, truth, True, False), fitted, None),
            MODES[2]: (_voyage_with_truth(voyage, truth, False, True), fitted, None),
            MODES[3]: (voyage, true_wind, curve),
            MODES[4]: (_voyage_with_truth(voyage, truth, True, True), true_wind, curve)}
    series = {}
    for mode, (vo, cfg, c) in runs.items():
        v = analyze_voyage(vo, cfg, c).verdicts
        series[mode] = (vo.t_s[v.starts], v.ratio_max)
    failures = true_failures(case, vessel, sc, voyage)
    return {"case": case.name, "hours": voyage.duration_s / 3600.0, "series": series,
            "failures": [(f.onset_s, f.end_s, f.effectiveness, f.load) for f in failures]}


def main(argv=None) -> int:
    fourier = "--fourier" in (sys.argv[1:] if argv is None else argv)
    wanted = [c for c in matrix("tune") if c.condition["kind"] in ("anywhere", "fault_free")
              and c.condition.get("severity") != "loss30"]
    with ProcessPoolExecutor(2) as pool:
        cases = list(pool.map(_case, [(c, "fourier" if fourier else None) for c in wanted]))
    rows = [score_series(cases, mode, q) for mode in MODES for q in RATIO_LEVELS]
    out = {"command": "python -m benchmarks.fdi.model_truth" + (" --fourier" if fourier else ""), "logs": len(cases),
           "fault_free_hours": round(float(sum(c["hours"] for c in cases if not c["failures"])), 1), "rows": rows}
    return write_probe_results("fdi-model-truth-fourier.json" if fourier else "fdi-model-truth.json", out)


if __name__ == "__main__":
    raise SystemExit(main())
