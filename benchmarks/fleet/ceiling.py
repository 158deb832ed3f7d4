"""What two worker processes can get on this machine at all: the same work run once alone and twice at the same
time, for a pure-Python loop (CPU only), a numpy pass over arrays larger than the cache (memory bandwidth), and
`dpfdi-batch analyze` of one log (summary only). The speed-up is 2 x (time alone) / (time of the pair).

    python -m benchmarks.fleet.ceiling --log benchmarks/data/speed/voyage_24h.mcap

Results: benchmarks/results/fleet-ceiling.json. Run it on an otherwise idle machine.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

PY_LOOP = "s = 0\nfor i in range(60_000_000):\n    s += i * i\n"
NUMPY_PASS = ("import numpy as np\na = np.ones((8_000_000,))\nb = np.ones((8_000_000,))\n"
              "for _ in range(150):\n    c = a * 1.0001 + b\n")


def _pair(commands: list[list[str]]) -> tuple[float, float]:
    """Wall time of the first command alone, then of two copies started together."""
    t0 = time.perf_counter()
    if subprocess.run(commands[0], capture_output=True).returncode not in (0, 1):  # analyze: 1 = failure found
        raise SystemExit(f"{commands[0]}: failed")
    alone = time.perf_counter() - t0
    t0 = time.perf_counter()
    procs = [subprocess.Popen(c, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL) for c in commands]
    for p in procs:
        if p.wait() not in (0, 1):
            raise SystemExit(f"{commands}: failed")
    return alone, time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--log", type=Path, required=True)
    ap.add_argument("--results", type=Path, default=ROOT / "benchmarks" / "results" / "fleet-ceiling.json")
    args = ap.parse_args(argv)
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        jobs = {"python loop": [[sys.executable, "-c", PY_LOOP]] * 2,
                "numpy memory pass": [[sys.executable, "-c", NUMPY_PASS]] * 2,
                f"analyze {args.log.name}, summary only": [
                    [sys.executable, "-m", "dpfdi_batch", "analyze", str(args.log), "--out", f"{tmp}/{k}",
                     "--no-report", "--no-mcap"] for k in range(2)]}
        for name, commands in jobs.items():
            alone, pair = _pair(commands)
            rows[name] = {"alone_s": round(alone, 2), "pair_s": round(pair, 2), "speedup": round(2 * alone / pair, 3)}
            print(name, rows[name], flush=True)
    log = args.log.resolve()
    shown = log.relative_to(ROOT) if log.is_relative_to(ROOT) else log
    cmd = f"python -m benchmarks.fleet.ceiling --log {shown}"
    doc = {"date": time.strftime("%Y-%m-%d"), "command": cmd, "rows": rows}
    args.results.write_text(json.dumps(doc, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
