"""What kind of episode the default raises, true or false (issue 34): for every episode of every log of a subset,
whether it matched a failure, was a false alarm or a repeat, what raised it (window limit, window evidence, either
sequential test, later failure), how long it lasted (to the log's end or not), what its isolation named (a thruster,
only a group, or neither, with the group's probability), the share of the misfit its failure explained, and whether a
change of current or a wind-load error would explain it as well (the caveats' checks). The benchmark's results files
count false alarms; this says what they were, so a rule against them can be weighed against what it would cost the
true detections.

    python -m benchmarks.fdi.episode_kinds outside-tune tune-seas   # benchmarks/results/episode-kinds-<subsets>.json
"""

from __future__ import annotations

import argparse
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from datetime import date

from dpfdi_batch.evaluation import during_failure, match
from dpfdi_batch.fdi.analysis import analyze_voyage
from dpfdi_batch.fdi.explain import caveats
from dpfdi_batch.fdi.methods import DEFAULT

from .matrix import matrix
from .run import load_case, provenance, true_failures, write_probe_results


def case_episodes(case) -> list[dict]:
    """Every episode of one case's default analysis, with what it was and what raised it."""
    vessel, sc, voyage = load_case(case)
    failures = true_failures(case, vessel, sc, voyage)
    analysis = analyze_voyage(voyage, DEFAULT)
    docs = [{"detected_at_s": e.detected_at_s} for e in analysis.episodes]
    matched, _false, _repeats = match(docs, failures)
    hit = {id(m) for m in matched if m is not None}
    rows = []
    for k, (e, d) in enumerate(zip(analysis.episodes, docs, strict=True)):
        kind = ("detection" if id(d) in hit else "repeat" if during_failure(e.detected_at_s, failures)
                else "false alarm")
        said = caveats(analysis, k)
        rows.append({"case": case.name, "kind": kind, "alarm": e.span.alarm, "detected_at_s": e.detected_at_s,
                     "lasted_s": None if e.ended_at_s is None else round(e.ended_at_s - e.detected_at_s, 1),
                     "to_log_end": e.ended_at_s is None, "named": "thruster" if e.thruster else
                     "group" if e.group else "neither", "group_probability": round(e.group_probability, 3),
                     "effectiveness": None if e.effectiveness is None else round(e.effectiveness, 3),
                     "explained": round(float(e.isolation.explained), 3),
                     "current_as_well": any("change of current" in c and "as well" in c for c in said),
                     "wind_as_well": any("wind load" in c and "as well" in c for c in said)})
    return rows


def _summary(rows: list[dict]) -> list[dict]:
    """Counts per (subset, kind, named, raised by, to the log's end)."""
    out: dict[tuple, int] = {}
    for r in rows:
        key = (r["subset"], r["kind"], r["named"], r["alarm"], r["to_log_end"])
        out[key] = out.get(key, 0) + 1
    return [{"subset": k[0], "kind": k[1], "named": k[2], "alarm": k[3], "to_log_end": k[4], "episodes": n}
            for k, n in sorted(out.items())]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("subsets", nargs="+")
    ap.add_argument("--every", type=int, default=1, help="every K-th log of each subset")
    ap.add_argument("--jobs", type=int, default=2)
    argv = sys.argv[1:] if argv is None else argv
    args = ap.parse_args(argv)
    started = time.time()
    rows: list[dict] = []
    with ProcessPoolExecutor(args.jobs) as pool:
        for subset in args.subsets:
            cases = matrix(subset)[:: args.every]
            for case_rows in pool.map(case_episodes, cases):
                rows += [{"subset": subset, **r} for r in case_rows]
    doc = {"meta": {"date": date.today().isoformat(), "subsets": args.subsets, "every": args.every,
                    "method": DEFAULT.name, "seconds": round(time.time() - started),
                    "command": "python -m benchmarks.fdi.episode_kinds " + " ".join(argv),
                    **provenance({DEFAULT.name: DEFAULT})},
           "rows": _summary(rows), "episodes": rows}
    return write_probe_results(f"episode-kinds-{'-'.join(args.subsets)}.json", doc)


if __name__ == "__main__":
    raise SystemExit(main())
