"""Speed and memory benchmark: every stage of `analyze` against a bare read-and-decode of the same file.

    python -m benchmarks.speed.run                 # 1 h, 6 h and 24 h logs (10 Hz pose)
    python -m benchmarks.speed.run --hours 1 6 24 48

Each measurement runs in a fresh Python process so that peak RSS belongs to that stage alone. The bare loop
is what any tool must do at least: `mcap.reader.make_reader(f).iter_messages()` with `json.loads` of every
payload. Logs are cached in benchmarks/data/speed/.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

BARE = """
import json, sys
from mcap.reader import make_reader
n = 0
with open(sys.argv[1], "rb") as fh:
    for _schema, _channel, message in make_reader(fh).iter_messages():
        json.loads(message.data)
        n += 1
print(json.dumps({"messages": n}))
"""

STAGES = """
import json, sys, time
from pathlib import Path
t = {}
t0 = time.perf_counter()
from dpfdi_batch.logio import read_log
from dpfdi_batch.ingest import build_voyage
from dpfdi_batch.runner import resolve_vessel
from dpfdi_batch.fdi.analysis import analyze_voyage
from dpfdi_batch.fdi.methods import METHODS
from dpfdi_batch.model.windfit import fit_wind
t["import"] = time.perf_counter() - t0
stage = sys.argv[2]
t0 = time.perf_counter()
raw = read_log(sys.argv[1])
t["read"] = time.perf_counter() - t0
t0 = time.perf_counter()
vessel, _ = resolve_vessel(raw, None)
voyage = build_voyage(raw, vessel)
t["resample"] = time.perf_counter() - t0
del raw
if stage != "ingest":
    cfg = METHODS["default"]
    n = int(cfg.calibration_s * cfg.fit_fraction * voyage.rate_hz)
    import numpy as np
    t0 = time.perf_counter()
    fit_wind(vessel, voyage.t_s[:n], voyage.eta[:n], voyage.nu[:n], np.nan_to_num(voyage.thrust[:n]),
             np.nan_to_num(voyage.wind_ne[:n]), voyage.valid[:n], cfg.wind)
    t["wind_fit"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    analysis = analyze_voyage(voyage, cfg)
    t["detection_and_isolation"] = time.perf_counter() - t0 - t["wind_fit"]
    t["episodes"] = len(analysis.episodes)
print(json.dumps(t))
"""

ANALYZE = """
import json, sys, time
from pathlib import Path
t0 = time.perf_counter()
from dpfdi_batch.runner import analyze_file
r = analyze_file(Path(sys.argv[1]), Path(sys.argv[2]), report=sys.argv[3] == "1", annotated=sys.argv[4] == "1")
print(json.dumps({"seconds": time.perf_counter() - t0, "episodes": len(r.summary["episodes"])}))
"""

COPY = """
import json, shutil, sys, time, tempfile
from pathlib import Path
from dpfdi_batch.runner import _read_voyage
from dpfdi_batch.fdi.analysis import analyze_voyage
from dpfdi_batch.fdi.methods import METHODS
from dpfdi_batch.fdi.evidence import evidence
from dpfdi_batch.logio.copying import plan_copy
from dpfdi_batch.report.annotated import write_annotated
log, out = Path(sys.argv[1]), Path(sys.argv[2])
voyage, _source, facts = _read_voyage(log, None, None)
analysis = analyze_voyage(voyage, METHODS["default"])
ev = evidence(analysis)
t0 = time.perf_counter()
shutil.copyfile(log, out / "plain-copy.mcap")
plain = time.perf_counter() - t0
t0 = time.perf_counter()
plan = plan_copy(log, facts.intact)
write_annotated(log, out / "annotated-alone.mcap", plan, analysis, ev, {}, {})
print(json.dumps({"annotated_copy_s": time.perf_counter() - t0, "file_copy_s": plain, "verbatim": plan.verbatim,
                  "output_mb": (out / "annotated-alone.mcap").stat().st_size / 1e6}))
"""


def measure(code: str, *args: str) -> dict:
    """Run `code` in a fresh interpreter; wall time and peak RSS (MB) from GNU time where present."""
    cmd = [sys.executable, "-c", code, *args]
    t0 = time.perf_counter()
    if Path("/usr/bin/time").exists():
        run = subprocess.run(["/usr/bin/time", "-f", "%M", *cmd], capture_output=True, text=True, check=True)
        rss = int(run.stderr.strip().splitlines()[-1]) / 1024
    else:
        import resource

        run = subprocess.run(cmd, capture_output=True, text=True, check=True)
        rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    wall = time.perf_counter() - t0
    return {"wall_s": wall, "peak_rss_mb": rss, **json.loads(run.stdout.strip().splitlines()[-1])}


def anchor_s(row: dict) -> float:
    """A row's bare read (s): the mean of the one before its measurements and the one after where both were made
    (the machine's speed drifts within a run; older results have the one before only)."""
    runs = [row[k]["wall_s"] for k in ("bare", "bare_after") if k in row]
    return sum(runs) / len(runs)


def make_log(hours: float, data: Path) -> Path:
    path = data / f"voyage_{hours:g}h.mcap"
    if not path.exists():
        subprocess.run([sys.executable, "-m", "dpfdi_batch", "simulate", "fault_free", "--duration",
                        str(hours * 3600), "--out", str(path)], check=True, capture_output=True)
    return path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--hours", type=float, nargs="+", default=[1.0, 6.0, 24.0])
    ap.add_argument("--data", type=Path, default=ROOT / "benchmarks" / "data" / "speed")
    ap.add_argument("--results", type=Path, default=ROOT / "benchmarks" / "results" / "speed.json")
    args = ap.parse_args(argv)
    args.data.mkdir(parents=True, exist_ok=True)
    rows = []
    for h in args.hours:
        log = make_log(h, args.data)
        out = args.data / f"out_{h:g}h"
        row = {"hours": h, "file_mb": log.stat().st_size / 1e6}
        row["bare"] = measure(BARE, str(log))
        row["ingest"] = measure(STAGES, str(log), "ingest")
        row["stages"] = measure(STAGES, str(log), "all")
        row["analyze_summary_only"] = measure(ANALYZE, str(log), str(out), "0", "0")
        row["analyze_with_report"] = measure(ANALYZE, str(log), str(out), "1", "0")
        row["analyze_full"] = measure(ANALYZE, str(log), str(out), "1", "1")
        out.mkdir(parents=True, exist_ok=True)
        row["annotated_copy"] = measure(COPY, str(log), str(out))
        row["bare_after"] = measure(BARE, str(log))  # the anchor again: the ratios are to the mean of the two
        rows.append(row)
        b = anchor_s(row)
        ratios = " | ".join(f"{k} {row[k]['wall_s'] / b:.2f}x {row[k]['peak_rss_mb']:.0f} MB" for k in
                            ("ingest", "analyze_summary_only", "analyze_with_report", "analyze_full"))
        print(f"{h:g} h ({row['file_mb']:.0f} MB, {row['bare']['messages']} messages): bare {b:.1f} s "
              f"({row['bare']['wall_s']:.1f} s before, {row['bare_after']['wall_s']:.1f} s after) "
              f"{row['bare']['peak_rss_mb']:.0f} MB | {ratios} | stages {row['stages']} | copy {row['annotated_copy']}",
              flush=True)
    args.results.parent.mkdir(parents=True, exist_ok=True)
    args.results.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
