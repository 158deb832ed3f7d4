"""Write the capability block of docs/BENCHMARKS.md from benchmarks/results/capability-drift-off.json.

    python -m benchmarks.capability.docs
"""

from __future__ import annotations

import json
from pathlib import Path

from ..fdi.docs import ROOT, results_folder, write_blocks
from ..fdi.run import md_table

ALLOCATION_TEXT = {"redistributed": "a DP that deselects the lost thruster and gives a saturated thruster's share to "
                                    "the others (what the plot assumes)",
                   "grouped": "the simulator's default DP (a group's thrusters share one demand, the lost thruster "
                              "still commanded)"}


def _case_rows(doc: dict) -> list[dict]:
    rows = []
    for run in doc["runs"]:
        for allocation, found in run["by_allocation"].items():
            measured = [r for r in found if r.get("measured_mps") is not None]
            cannot = [r for r in found if r.get("cannot_hold")]
            ratios = [r["ratio"] for r in measured]
            rows.append({
                "vessel": run["vessel"], "lost": run["lost"] + (" (the plot's worst)" if run["worst_case"] else ""),
                "DP allocation": allocation, "directions": len(found),
                "within 15 %": f"{sum(abs(x - 1) <= doc['criteria']['agreement'] for x in ratios)} of {len(ratios)}"
                if ratios else "-",
                "measured / predicted": f"{min(ratios):.2f} to {max(ratios):.2f}" if ratios else "-",
                "cannot hold, agreed": f"{sum(r['agrees'] for r in cannot)} of {len(cannot)}" if cannot else "-",
                "0.8x drifts off": f"{sum(r['drifts_off_at_0.8'] for r in measured)} of {len(measured)}"
                if measured else "-",
                "1.3x holds": f"{sum(r['holds_at_1.3'] for r in measured)} of {len(measured)}" if measured else "-"})
    return rows


def section(doc: dict) -> str:
    meta, crit = doc["meta"], doc["criteria"]
    lines = [f"Drift-off: position more than {crit['off_m']:g} m or heading more than {crit['off_deg']:g} deg off "
             f"the setpoint over the last {crit['hold_s']:g} s of a {crit['run_s']:g} s run; directions where the "
             f"plot holds more than {crit['max_speed_mps']:g} m/s are not run.", "",
             *md_table(_case_rows(doc), ("vessel", "lost", "DP allocation", "directions", "within 15 %",
                                         "measured / predicted", "cannot hold, agreed", "0.8x drifts off",
                                         "1.3x holds")), ""]
    for allocation, s in doc["summary"].items():
        lines.append(f"- {ALLOCATION_TEXT.get(allocation, allocation)}: {s['within_15_percent']} of "
                     f"{s['directions']} directions within 15 % on {' and '.join(s['vessels'])} (median ratio "
                     f"{s['ratio_median']:.2f}), {s['cannot_hold_agrees'][0]} of {s['cannot_hold_agrees'][1]} "
                     f"'cannot hold' directions agreed; a wind at 0.8x reserve drove her off in "
                     f"{s['drifts_off_at_0.8']} of {s['directions']}, one at 1.3x was held in {s['holds_at_1.3']}.")
    lines += ["", f"Command: `{meta['command']}` ({meta['date']}, {meta['seconds']} s, commit "
              f"{meta['commit'][:12]}); results `benchmarks/results/capability-drift-off.json`."]
    return "\n".join(lines)


def blocks(results: Path) -> list[tuple[Path, str, str]]:
    """The block this generator writes, as (file, marker name, text), from the results files in `results`."""
    path = results / "capability-drift-off.json"
    if not path.exists():
        raise SystemExit(f"{results}: no capability-drift-off.json; run python -m benchmarks.capability.drift_off")
    return [(ROOT / "docs" / "BENCHMARKS.md", "capability", section(json.loads(path.read_text())))]


def main(argv=None) -> int:
    return write_blocks(blocks(results_folder(__doc__, argv)))


if __name__ == "__main__":
    raise SystemExit(main())
