"""Sealed reporting sets: seeds for reporting drawn once, after every choice of a round is made, into a committed
file; each run of a reporting set recorded once with its commit and the sha256 of its results file.

    python -m benchmarks.sealed draw outside-report        # once: draws the seeds from the OS's entropy
    python -m benchmarks.sealed record outside-report benchmarks/results/fdi-outside-report-sealed.json

`benchmarks/results/sealed.json` holds both: `sets` (a set's seeds, when and at which commit they were drawn) and
`runs` (every results file made from a sealed set: never replaced; a later run is a new file beside it). A test
fails when a listed file is missing or differs from its recorded sha256.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import secrets
import subprocess
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SEALED = ROOT / "benchmarks" / "results" / "sealed.json"
SEEDS_PER_SET = 2


def load() -> dict:
    return json.loads(SEALED.read_text()) if SEALED.exists() else {"sets": {}, "runs": []}


def seeds(name: str) -> tuple[int, ...]:
    """The sealed seeds of a reporting set (an error while none are drawn: a reporting run needs them)."""
    doc = load()
    if name not in doc["sets"]:
        raise SystemExit(f"{SEALED}: no sealed set {name!r}; draw it once the round's choices are made")
    return tuple(doc["sets"][name]["seeds"])


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _commit() -> str:
    out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True)
    return out.stdout.strip() or "unknown"


def _write(doc: dict) -> None:
    SEALED.write_text(json.dumps(doc, indent=1) + "\n")


def draw(name: str) -> int:
    doc = load()
    if name in doc["sets"]:
        raise SystemExit(f"{SEALED}: {name!r} is drawn already ({doc['sets'][name]['drawn']}); sealed sets are never "
                         "drawn again")
    drawn = sorted(1000 + secrets.randbelow(10**6) for _ in range(SEEDS_PER_SET))
    doc["sets"][name] = {"seeds": drawn, "drawn": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
                         "commit": _commit()}
    _write(doc)
    print(name, drawn)
    return 0


def record(name: str, results: Path) -> int:
    doc = load()
    rel = str(results.resolve().relative_to(ROOT))
    if any(r["file"] == rel for r in doc["runs"]):
        raise SystemExit(f"{SEALED}: {rel} is recorded already; a rerun goes to a new file beside it")
    meta = json.loads(results.read_text())["meta"]
    doc["runs"].append({"set": name, "file": rel, "sha256": sha256(results), "date": meta["date"],
                        "commit": meta.get("commit", "unknown"), "command": meta["command"]})
    _write(doc)
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="what", required=True)
    d = sub.add_parser("draw", help="draw a set's seeds once")
    d.add_argument("name")
    r = sub.add_parser("record", help="record a results file made from a sealed set")
    r.add_argument("name")
    r.add_argument("results", type=Path)
    args = ap.parse_args(argv)
    return draw(args.name) if args.what == "draw" else record(args.name, args.results)


if __name__ == "__main__":
    raise SystemExit(main())
