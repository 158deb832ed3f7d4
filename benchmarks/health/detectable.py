"""Does `detectable_loss` say which losses detection finds? Each failure of the matrix (onsets anywhere) is set
against the failed thruster's `detectable_loss` in its own log's summary: a loss is predicted detectable when the
share of command it took is at least that (and that is under 1: 1 says not even a total loss would be seen). Then:
how many of the predicted are found, and how many of the others. The same for the windows' detectable loss alone
(what `detectable_loss` was before the sequential test's counted).

    python -m benchmarks.health.detectable      # benchmarks/results/health-detectable.json; ~8 min on 2 cores
"""

from __future__ import annotations

import time
from concurrent.futures import ProcessPoolExecutor
from datetime import date

from dpfdi_batch.evaluation import match
from dpfdi_batch.fdi.analysis import analyze_voyage
from dpfdi_batch.fdi.health import window_detectable_loss
from dpfdi_batch.fdi.methods import DEFAULT

from ..fdi.matrix import matrix
from ..fdi.run import load_case, true_failures, write_probe_results

SUBSETS = ("tune", "report")
ESTIMATES = {"detectable_loss (windows or sequential test)": "both", "windows alone": "windows"}


def _case(case) -> list[dict]:
    vessel, sc, voyage = load_case(case)
    a = analyze_voyage(voyage, DEFAULT)
    truth = true_failures(case, vessel, sc, voyage)
    found, _, _ = match([{"detected_at_s": e.detected_at_s} for e in a.episodes], truth)
    windows = window_detectable_loss(a)
    out = []
    for f, hit in zip(truth, found, strict=True):
        if f.from_start:
            continue
        j = vessel.names.index(f.thruster)
        out.append({"case": case.name, "severity": case.condition.get("severity"), "lost_share": 1.0 - f.effectiveness,
                    "load": f.load, "both": float(a.health.detectable_loss[j]), "windows": float(windows[j]),
                    "found": hit is not None})
    return out


def is_predicted(r: dict, key: str) -> bool:
    """The loss took at least the detectable share of command (1 means not even a total loss would be seen)."""
    return r[key] < 1.0 and r["lost_share"] >= r[key]


def score(rows: list[dict], key: str) -> dict:
    predicted = [r for r in rows if is_predicted(r, key)]
    others = [r for r in rows if not is_predicted(r, key)]

    def found(rs):
        return round(sum(r["found"] for r in rs) / len(rs), 3) if rs else None

    return {"failures": len(rows), "predicted_detectable": len(predicted), "found_of_predicted": found(predicted),
            "found_of_the_others": found(others)}


def main() -> int:
    t0 = time.time()
    out_rows, failures = [], []
    for subset in SUBSETS:
        cases = [c for c in matrix(subset) if c.condition["kind"] == "anywhere" and c.doc["failures"]]
        with ProcessPoolExecutor(2) as pool:
            rows = [r for rs in pool.map(_case, cases) for r in rs]
        failures += [{"subset": subset, **r} for r in rows]
        for name, key in ESTIMATES.items():
            for severity in ("all", "total", "loss50", "loss30"):
                sel = [r for r in rows if severity == "all" or r["severity"] == severity]
                out_rows.append({"subset": subset, "estimate": name, "severity": severity, **score(sel, key)})
    doc = {"command": "python -m benchmarks.health.detectable", "date": date.today().isoformat(),
           "seconds": round(time.time() - t0), "rows": out_rows, "failures": failures}
    return write_probe_results("health-detectable.json", doc)


if __name__ == "__main__":
    raise SystemExit(main())
