"""Write the speed tables of docs/BENCHMARKS.md from committed results.

    python -m benchmarks.speed.docs

Reads benchmarks/results/speed.json (and speed-48h.json, writers.json, encodings.json, fleet.json,
fleet-night.json, fleet-ceiling.json where present) and replaces what stands between the `<!-- speed:begin -->`
and `<!-- speed:end -->` markers, so every figure there is backed by a file.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..fdi.docs import optional_json, results_folder, write_blocks
from .run import anchor_s

ROOT = Path(__file__).resolve().parents[2]
STAGES = ("ingest", "analyze_summary_only", "analyze_with_report", "analyze_full")
# later runs of issue 39, each shown with its read alone: (file, date, after what, command)
LATER_RUNS = (("speed-2026-12-25.json", "2026-12-25", "issue 39's first step (the read at the message indexes' "
               "offsets)", "python -m benchmarks.speed.run --hours 1 6 --results "
               "benchmarks/results/speed-2026-12-25.json"),
              ("speed-2026-12-25-steps.json", "2026-12-25", "issue 39's second step (the sequential test over "
               "every thruster at once on contiguous slices, the wind fit's bias columns counted once, no "
               "scipy.signal at start-up)", "python -m benchmarks.speed.run --hours 1 6 24 --results "
               "benchmarks/results/speed-2026-12-25-steps.json"),
              ("speed-2026-12-25-long.json", "2026-12-25", "the same step, on logs of two days and a week",
               "python -m benchmarks.speed.run --hours 48 168 --results benchmarks/results/speed-2026-12-25-long.json"),
              ("speed-2026-12-25-lazy.json", "2026-12-25", "a rejected alarm judged only over its own span (it "
               "judged the rest of the log again each time)", "python -m benchmarks.speed.run --hours 24 168 "
               "--results benchmarks/results/speed-2026-12-25-lazy.json"),
              ("speed-2026-12-25-memory.json", "2026-12-25", "the memory steps (windows' residuals in batches, each "
               "thruster's force made when the sequential test asks, the wind fit's normal equations summed by parts, "
               "resampling by searchsorted; the 24 h row ran beside light docs work, the 168 h one on a quiet "
               "machine)", "python -m benchmarks.speed.run --hours 24 168 "
               "--results benchmarks/results/speed-2026-12-25-memory.json"),
              ("speed-2026-12-25-memory24.json", "2026-12-25", "the same steps, the 24 h log again on a quiet "
               "machine (its bare read took 49 s here against 33 s in the run before: the anchor moves between "
               "runs more than the tool does)", "python -m benchmarks.speed.run --hours 24 "
               "--results benchmarks/results/speed-2026-12-25-memory24.json"),
              ("speed-2026-12-25-annotated.json", "2026-12-25", "the annotated MCAP's messages written a block at "
               "a time", "python -m benchmarks.speed.run --hours 168 "
               "--results benchmarks/results/speed-2026-12-25-annotated.json"),
              ("speed-2026-12-25-decode.json", "2026-12-25", "a JSON topic's later batches parsed to its first "
               "batch's schema, and resampling without whole-log temporaries", "python -m benchmarks.speed.run "
               "--hours 24 168 --results benchmarks/results/speed-2026-12-25-decode.json"),
              ("speed-2026-12-25-scan.json", "2026-12-25", "the sequential test's scan in buffers made once and "
               "the model's step without its second heading cosine and sine (its bare read took 49 s here against "
               "38 s in the run before: the ratios move with it)", "python -m benchmarks.speed.run --hours 24 "
               "--results benchmarks/results/speed-2026-12-25-scan.json"),
              ("speed-2026-12-25-anchor.json", "2026-12-25", "the speed benchmark's second bare read (after each "
               "row's other measurements; the ratios to the mean of the two), the tool's code as in the run before",
               "python -m benchmarks.speed.run --hours 24 --results benchmarks/results/speed-2026-12-25-anchor.json"))
WEEK_RSS_TARGET_MB = 1000.0  # issue 39: peak RSS of `analyze` on a 168 h log
TARGETS_24H = (("read_log alone", "read", 0.10), ("analyze, summary only", "analyze_summary_only", 0.25),
               ("analyze, every output", "analyze_full", 0.35))  # issue 39's targets, ratios to the bare read


def _row(r: dict) -> str:
    b = anchor_s(r)
    ratios = " | ".join(f"{r[k]['wall_s'] / b:.2f}x, {r[k]['peak_rss_mb']:.0f} MB" for k in STAGES)
    c = r.get("annotated_copy", {})
    copy = f"{c['annotated_copy_s']:.2f} s ({c['file_copy_s']:.2f} s)" if c else "-"
    eps = r["analyze_summary_only"].get("episodes", "-")
    bare = f"{b:.1f} s" + (f" ({r['bare']['wall_s']:.1f} s before, {r['bare_after']['wall_s']:.1f} s after)"
                           if "bare_after" in r else "")
    return (f"| {r['hours']:g} h, {r['file_mb']:.0f} MB | {_n(r['bare']['messages'])} | {bare} | {ratios} | {copy} "
            f"| {eps} |")


def _n(x: int) -> str:
    return f"{x:,}".replace(",", " ")


def encodings_table(rows: list[dict]) -> list[str]:
    out = [f"Reading the {rows[0]['hours']:g} h voyage in each message encoding "
           "(`python -m benchmarks.speed.encodings`, `benchmarks/results/encodings.json`): `read_log` decodes "
           "into polars columns, the library loop only "
           "decodes (`json.loads`, or `iter_decoded_messages` with the ROS 2 or protobuf decoder factory):", "",
           "| encoding | file | messages | read_log | library loop |", "|---|---|---|---|---|"]
    out += [f"| {r['encoding']} | {r['file_mb']:.0f} MB | {_n(r['read_log']['messages'])} | "
            f"{r['read_log']['seconds']:.1f} s | {r['library_loop']['seconds']:.1f} s |" for r in rows]
    return [*out, ""]


def fleet_lines(f: dict, name: str = "fleet.json", ceiling: dict | None = None) -> list[str]:
    h = f["hours_per_minute"]
    command = f.get("command", "python -m benchmarks.fleet.run --logs 20")
    return [f"Fleet batch, {f['logs']} logs ({f['log_hours']:.1f} h of log), summaries only "
            f"(`{command}`, `benchmarks/results/{name}`):", "",
            "| run | seconds | hours of log per minute |", "|---|---|---|",
            f"| `--jobs 1` | {f['jobs1_s']:.1f} | {h['jobs1']:.0f} |",
            f"| `--jobs 2` | {f['jobs2_s']:.1f} | {h['jobs2']:.0f} |",
            f"| `--jobs 2 --scheduler local` (Dask LocalCluster, its start included) | {f['dask_local2_s']:.1f} | "
            f"{h['dask_local2']:.0f} |",
            *([f"| `--scheduler tcp://...` (a scheduler and 2 workers started beforehand) | "
               f"{f['dask_running2_s']:.1f} | {h['dask_running2']:.0f} |"] if "dask_running2_s" in f else []),
            f"| second run, every log up to date | {f['rerun_skip_s']:.1f} | |", "",
            f"Speed-up with 2 workers {f['speedup_2_workers']:.2f}x; Dask's overhead against the process pool "
            f"{f['dask_overhead']:.0%} with a LocalCluster"
            + (f", {f['dask_running_overhead']:.0%} on a running cluster" if "dask_running_overhead" in f else "")
            + ".", "", *ceiling_lines(ceiling)]


def ceiling_lines(c: dict | None) -> list[str]:
    """What two processes can get on this machine at all (benchmarks/fleet/ceiling.py)."""
    if not c:
        return []
    rows = [f"| {name} | {r['alone_s']:.1f} | {r['pair_s']:.1f} | {r['speedup']:.2f}x |"
            for name, r in c["rows"].items()]
    return [f"What two processes get on this machine (`{c['command']}`, `benchmarks/results/fleet-ceiling.json`, "
            f"{c['date']}): the same work alone, then two copies at once; speed-up = 2 x alone / pair.", "",
            "| work | alone [s] | two at once [s] | speed-up |", "|---|---|---|---|", *rows, ""]


def per_hour(r: dict) -> float:
    """`analyze` (summary only) seconds per hour of log on a row's log."""
    return r["analyze_summary_only"]["wall_s"] / r["hours"]


def later_lines(run: dict) -> list[str]:
    """A later run's rows, each with its read alone, and issue 39's 24 h targets where the run has a 24 h row."""
    lines = [f"A later run, on {run['date']}, after {run['after']} (`{run['command']}`, "
             f"`benchmarks/results/{run['file']}`), with each row's read alone:", "",
             "| log | messages | bare read + decode | read_log alone | ingest (read, resample) | analyze, summary only "
             "| + PNG/HTML report | + annotated MCAP | annotated copy alone (plain file copy) | episodes |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in run["rows"]:
        read = f"{r['stages']['read']:.2f} s ({r['stages']['read'] / anchor_s(r):.2f}x)"
        cells = _row(r).split(" | ")
        lines.append(" | ".join([*cells[:3], read, *cells[3:]]))
    day = next((r for r in run["rows"] if r["hours"] == 24), None)
    if day is not None:
        b = anchor_s(day)
        ratio = {key: (day["stages"]["read"] if key == "read" else day[key]["wall_s"]) / b for _, key, _ in TARGETS_24H}
        said = [f"{what} {ratio[key]:.2f}x against <= {target:.2f}x: {'met' if ratio[key] <= target else 'not met'}"
                for what, key, target in TARGETS_24H]
        lines += ["", "Issue 39's targets on the 24 h row: " + "; ".join(said) + "."]
    week = next((r for r in run["rows"] if r["hours"] == 168), None)
    if week is not None:
        rss = max(week[k]["peak_rss_mb"] for k in ("analyze_summary_only", "analyze_with_report", "analyze_full"))
        per_h = "; ".join(f"{r['hours']:g} h: {per_hour(r):.2f} s" for r in run["rows"])
        lines += ["", f"Issue 39's week target: peak RSS of `analyze` on the 168 h log {rss:.0f} MB against <= "
                  f"{WEEK_RSS_TARGET_MB:.0f} MB: {'met' if rss <= WEEK_RSS_TARGET_MB else 'not met'}. `analyze`, "
                  f"summary only, per hour of log in this run: {per_h}"
                  + (" (the 24 h row is of another run)." if day is None else
                     f"; the week's against the day's: {per_hour(week) / per_hour(day) - 1.0:+.0%} (target: "
                     "within 10 %).")]
    return [*lines, ""]


def section(rows: list[dict], writers: dict | None, encodings: list[dict] | None = None,
            fleet: dict | None = None, night: dict | None = None, ceiling: dict | None = None,
            later: list[dict] | None = None) -> str:
    lines = ["| log | messages | bare read + decode | ingest (read, resample) | analyze, summary only | "
             "+ PNG/HTML report | + annotated MCAP | annotated copy alone (plain file copy) | episodes |",
             "|---|---|---|---|---|---|---|---|---|", *(_row(r) for r in rows), ""]
    if len(rows) > 1:
        per_h = [f"{r['hours']:g} h: {r['analyze_full']['wall_s'] / r['hours']:.1f} s per hour of log" for r in rows]
        lines += ["Cost per hour of log, `analyze` with every output (wall time of a fresh process, imports "
                  "included): " + "; ".join(per_h) + ".", ""]
    for run in later or ():
        lines += later_lines(run)
    if writers:
        n = writers["messages"]
        fox = writers.get("foxglove_sdk_s")
        lines += [f"Writers, {_n(n)} `/dpfdi/residual` messages (`python -m benchmarks.speed.writers`, "
                  "`benchmarks/results/writers.json`):", "",
                  "| writer | seconds |", "|---|---|",
                  f"| numpy chunk packer (`RecordWriter.add_messages`, used) | {writers['recordwriter_s']:.2f} |",
                  f"| mcap Python `Writer`, one `add_message` per message | {writers['mcap_writer_s']:.2f} |",
                  f"| foxglove-sdk native writer, one `log` per message | "
                  f"{'not installed' if fox is None else f'{fox:.2f}'} |",
                  f"| payloads by f-string per message | {writers['format_fstrings_s']:.2f} |",
                  f"| payloads by polars `write_ndjson` (used) | {writers['format_polars_ndjson_s']:.2f} |", ""]
    if encodings:
        lines += encodings_table(encodings)
    if fleet:
        lines += fleet_lines(fleet)
    if night:
        lines += fleet_lines(night, "fleet-night.json", ceiling)
    return "\n".join(lines).rstrip()


def blocks(results: Path) -> list[tuple[Path, str, str]]:
    """The block this generator writes, as (file, marker name, text), from the results files in `results`."""
    rows = json.loads((results / "speed.json").read_text()) + (optional_json(results / "speed-48h.json") or [])

    def optional(name: str):
        return optional_json(results / name)

    later = [{"rows": doc, "file": file, "date": day, "after": after, "command": command}
             for file, day, after, command in LATER_RUNS if (doc := optional(file)) is not None]
    return [(ROOT / "docs" / "BENCHMARKS.md", "speed",
             section(sorted(rows, key=lambda r: r["hours"]), optional("writers.json"), optional("encodings.json"),
                     optional("fleet.json"), optional("fleet-night.json"), optional("fleet-ceiling.json"), later))]


def main(argv=None) -> int:
    return write_blocks(blocks(results_folder(__doc__, argv)))


if __name__ == "__main__":
    raise SystemExit(main())
