"""Tried for issue 11, not adopted: longer detection windows and other bias memories. A small loss (a 50 % loss of a
thruster at 15 to 40 % load takes 10 to 25 kN) might show better over a longer window, where the signal grows as
the window squared and the wave drift's share should average out; and a shorter bias memory tracks the wave drift
more closely. Each variant is the default with that one change, on the tuning seeds' logs with onsets anywhere and
their fault-free logs (30 % losses left out), scored two ways:

- its window ratio before any confirmation, by the time a window ends (what is known by then, fair across window
  lengths): fault-free excursions above a level, total losses at 15 % load or more seen within 120 s of onset and
  50 % losses within 600 s;
- its episodes (the whole method): false alarms, total and 50 % losses detected, delays of the total losses.

    python -m benchmarks.fdi.window_length      # benchmarks/results/fdi-window-length.json; ~20 min on 2 cores
"""

from __future__ import annotations

import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from datetime import date

import numpy as np

from dpfdi_batch.evaluation import match
from dpfdi_batch.fdi.analysis import analyze_voyage

from .force_signature import MERGE_S, RATIO_LEVELS
from .matrix import matrix
from .run import WINDOWS_DEFAULT, load_case, true_failures, write_probe_results

DEFAULT = WINDOWS_DEFAULT  # measured before the sequential test joined the default: its window ratio, as then
VARIANTS = {
    "default (60 s windows every 10 s, bias memory 300 s)": DEFAULT,
    "180 s windows every 30 s, bias memory 600 s": replace(DEFAULT, window_s=180.0, step_s=30.0, bias_memory_s=600.0),
    "300 s windows every 30 s, bias memory 600 s": replace(DEFAULT, window_s=300.0, step_s=30.0, bias_memory_s=600.0),
    "300 s windows every 30 s, bias memory 900 s": replace(DEFAULT, window_s=300.0, step_s=30.0, bias_memory_s=900.0),
    "bias memory 90 s": replace(DEFAULT, bias_memory_s=90.0),
    "bias memory 150 s": replace(DEFAULT, bias_memory_s=150.0),
    "bias memory 600 s": replace(DEFAULT, bias_memory_s=600.0),
}
TOTAL_SEEN_S, LOSS50_SEEN_S = 120.0, 600.0
LOAD = 0.15


def _case(case) -> dict:
    vessel, sc, voyage = load_case(case)
    failures = true_failures(case, vessel, sc, voyage)
    runs = {}
    for name, config in VARIANTS.items():
        a = analyze_voyage(voyage, config)
        t0 = voyage.t_s[a.verdicts.starts]
        runs[name] = {"start": t0, "end": t0 + config.window_s, "ratio": a.verdicts.ratio_max,
                      "episodes": [(e.detected_at_s, e.ended_at_s) for e in a.episodes]}
    return {"case": case.name, "hours": voyage.duration_s / 3600.0, "runs": runs, "true": failures,
            "failures": [(f.onset_s, f.end_s, f.effectiveness, f.load) for f in failures]}


def _kind(effectiveness: float) -> str:
    return "total" if effectiveness < 0.1 else "loss50"


def score_ratio(cases: list[dict], name: str, level: float) -> dict:
    """Fault-free excursions of the window ratio above `level` and the losses it sees, by window end time."""
    excursions, seen = 0, {"total": [], "loss50": []}
    for c in cases:
        run = c["runs"][name]
        start, end, x = run["start"], run["end"], run["ratio"]
        free = np.ones(len(start), dtype=bool)
        for onset, stop, eff, load in c["failures"]:
            free &= ~((end > onset) & (start < (np.inf if stop is None else stop) + 60.0))
            if onset > 0 and load is not None and load >= LOAD:
                horizon = TOTAL_SEEN_S if _kind(eff) == "total" else LOSS50_SEEN_S
                near = (end >= onset) & (end <= onset + horizon)
                seen[_kind(eff)].append(bool(np.any(x[near] > level)))
        over = end[free & (x > level)]
        excursions += 0 if not len(over) else 1 + int(np.sum(np.diff(over) > MERGE_S))
    return {"level": level, "fault_free_excursions": excursions,
            "total_seen_120s": round(float(np.mean(seen["total"])), 3),
            "loss50_seen_600s": round(float(np.mean(seen["loss50"])), 3)}


def score_episodes(cases: list[dict], name: str) -> dict:
    """The method's episodes, matched to the failures as the benchmark matches them (`evaluation.match`): false
    alarms, detections and total-loss delays."""
    false_alarms, found, delays = 0, {"total": [], "loss50": []}, []
    for c in cases:
        episodes = [{"detected_at_s": d, "ended_at_s": e} for d, e in c["runs"][name]["episodes"]]
        matched, false, _ = match(episodes, c["true"])
        false_alarms += false
        for f, e in zip(c["true"], matched, strict=True):
            if f.onset_s > 0 and f.load is not None and f.load >= LOAD:
                found[_kind(f.effectiveness)].append(e is not None)
                if e is not None and _kind(f.effectiveness) == "total":
                    delays.append(e["detected_at_s"] - f.onset_s)
    return {"false_alarms": false_alarms, "total_detected": round(float(np.mean(found["total"])), 3),
            "loss50_detected": round(float(np.mean(found["loss50"])), 3),
            "total_delay_median_s": round(float(np.median(delays)), 1),
            "total_delay_p95_s": round(float(np.percentile(delays, 95)), 1),
            "total_n": len(found["total"]), "loss50_n": len(found["loss50"])}


def main() -> int:
    wanted = [c for c in matrix("tune") if c.condition["kind"] in ("anywhere", "fault_free")
              and c.condition.get("severity") != "loss30"]
    t0 = time.time()
    with ProcessPoolExecutor(2) as pool:
        cases = list(pool.map(_case, wanted))
    rows = [{"variant": name, **score_episodes(cases, name),
             "ratio": [score_ratio(cases, name, q) for q in RATIO_LEVELS]} for name in VARIANTS]
    out = {"command": "python -m benchmarks.fdi.window_length", "date": date.today().isoformat(),
           "seconds": round(time.time() - t0), "logs": len(cases),
           "fault_free_log_hours": round(float(sum(c["hours"] for c in cases if not c["failures"])), 1), "rows": rows}
    return write_probe_results("fdi-window-length.json", out)


if __name__ == "__main__":
    raise SystemExit(main())
