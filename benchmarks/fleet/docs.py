"""Write the health-trend block of docs/BENCHMARKS.md from benchmarks/results/fleet-fouling.json (and
fleet-fouling-*.json for other night lengths, where made).

    python -m benchmarks.fleet.docs
"""

from __future__ import annotations

import json
from pathlib import Path

from ..fdi.docs import ROOT, results_folder, write_blocks


def _row(name: str, doc: dict, subset: str) -> str:
    s = doc[subset]
    meta = doc["meta"]
    seeds = meta["tune_seeds"] if subset == "tune" else meta["report_seeds"]
    mae = "-" if s["bow_estimate_mae"] is None else f"{s['bow_estimate_mae']:.3f}"
    other = "-" if s["other_groups_estimate_mae"] is None else f"{s['other_groups_estimate_mae']:.3f}"
    return (f"| {meta['hours_per_voyage']:g} h | {subset} ({', '.join(map(str, seeds))}) | "
            f"{s['fouling_flagged']} of {s['fouling_months']} | {s['wrong_group_flagged']} | "
            f"{s['clean_false_flags']} of {s['clean_months']} | {mae} | {other} | `{name}` |")


def section(docs: dict[str, dict]) -> str:
    first = next(iter(docs.values()))["meta"]
    lines = [f"Months of 30 nightly logs of the OSV-83 (hull off its vessel file by 3 to 10 %, weather drawn anew "
             f"each night), {first['fouling']} over the month, and the same months without fouling. Rule: "
             f"{first['rule']}.", "",
             "| night | seeds | fouling months flagged (bow group) | fouling months with another group flagged | "
             "clean months flagged | bow estimate MAE | other groups' MAE | results |",
             "|---|---|---|---|---|---|---|---|"]
    for name, doc in docs.items():
        lines += [_row(name, doc, "tune"), _row(name, doc, "report")]
    commands = sorted({d["meta"]["command"] for d in docs.values()})
    lines += ["", "Commands: " + "; ".join(f"`{c}`" for c in commands) + f" ({first['date']}). The estimate's "
              "error is against the truth relative to the baseline voyage (the bow group is bow1 and bow2: "
              "a 30 % loss of bow1 is 15 % of the group)."]
    return "\n".join(lines)


def blocks(results: Path) -> list[tuple[Path, str, str]]:
    """The block this generator writes, as (file, marker name, text), from the results files in `results`."""
    docs = {p.name: json.loads(p.read_text()) for p in sorted(results.glob("fleet-fouling*.json"))}
    if not docs:
        raise SystemExit(f"{results}: no fleet-fouling*.json; run python -m benchmarks.fleet.fouling first")
    return [(ROOT / "docs" / "BENCHMARKS.md", "fleet-health", section(docs))]


def main(argv=None) -> int:
    return write_blocks(blocks(results_folder(__doc__, argv)))


if __name__ == "__main__":
    raise SystemExit(main())
