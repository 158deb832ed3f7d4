"""Write the benchmark tables of docs/BENCHMARKS.md and the README's headline figures from committed results.

    python -m benchmarks.fdi.docs

Reads benchmarks/results/fdi-report-only.json (the reporting seeds), fdi-tune-only.json (the tuning seeds) and
fdi-fresh-only.json (fault-free logs of two further seeds), fdi-trips-only.json (thrusters back within four
minutes), fdi-window-length.json (longer windows, other bias memories), fdi-loss-statistic.json (other inputs to the
sequential test) and health-detectable.json (whether `detectable_loss` says which losses are found), and
replaces what stands between the `<!-- fdi-anywhere:begin -->` and `<!-- fdi-anywhere:end -->` markers of
docs/BENCHMARKS.md (and between its `fdi-episode-end` and `fdi-glr-memory` markers, from the files of
EPISODE_END_RUNS, GLR_MEMORY_TUNING and GLR_MEMORY_RUNS, and its `fdi-targets` markers, issue 11's targets with
whether each is met, also from UNTUNED_FALSE_ALARMS) and between the `fdi-headline` and `fdi-targets` markers of
README.md, so that every number there is backed by a file in the repository.
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

import numpy as np

from dpfdi_batch.evaluation import HELD_SPAN_S

from .matrix import FRESH_SEEDS
from .run import PAIR_MEAN, ROOT, SEVENTH_DEFAULT, _fmt, md_table
from .targets import (
    headline_lines,
    load_words,
    met_text,
    onset_text,
    poisson_rate,
    share_row,
    share_text,
    target_lines,
    wilson,
)

RESULTS = ROOT / "benchmarks" / "results"
COLUMNS = ("method", "failures", "detection_rate", "false_alarms_per_hour", "fault_free_hours", "repeats_per_failure",
           "delay_median_s", "delay_p95_s", "group_accuracy", "named_right", "wrong_at_p08", "effectiveness_mae",
           "onset_error_median_s", "onset_in_interval", "recovery_end_error_median_s", "recovery_ended_within_120s",
           "judgeable_ended_within_120s",
           "permanent_one_episode", "errors")
TARGET_COLUMNS = ("method", "severity", "failures", "detection_rate", "delay_median_s", "delay_p95_s",
                  "group_accuracy", "named_right", "effectiveness_mae")


def _share_interval(share: float, n: int) -> str:
    k = round(share * n)
    lo, hi = wilson(k, n)
    return f"{share:.3g} ({lo:.2f}-{hi:.2f})"


def with_intervals(row: dict) -> dict:
    """A stored table row with its shares and false-alarm rate as "point (low-high)", 95 % Wilson and exact Poisson
    intervals; each count is recovered from the row (a share times its denominator: failures, detections, those
    that named a thruster; a rate times the fault-free hours). A share whose denominator the row lacks stays a
    point."""
    out = dict(row)
    n, rate = row.get("failures"), row.get("detection_rate")
    detected = round(rate * n) if n and rate is not None else 0
    if n and rate is not None:
        out["detection_rate"] = _share_interval(rate, n)
    for col in ("group_accuracy", "before_dp_warning", "thruster_accuracy", "thruster_named"):
        if detected and row.get(col) is not None:
            out[col] = _share_interval(row[col], detected)
    named = round(row["thruster_named"] * detected) if detected and row.get("thruster_named") is not None else 0
    if named and row.get("named_right") is not None:
        out["named_right"] = _share_interval(row["named_right"], named)
    hours, fa = row.get("fault_free_hours"), row.get("false_alarms_per_hour")
    if hours and fa is not None:
        lo, hi = poisson_rate(_alarm_count(row), hours)
        out["false_alarms_per_hour"] = f"{fa:.3g} ({lo:.3g}-{hi:.3g})"
    return out


def _rate(row: dict, key: str) -> str:
    """row[key] as printed, with its interval where `with_intervals` gives it one."""
    v = with_intervals(row)[key]
    return v if isinstance(v, str) else _fmt(v)


def interval_table(rows: list[dict], cols) -> list[str]:
    """md_table with the rows' rates given their 95 % intervals (`with_intervals`)."""
    return md_table([with_intervals(r) for r in rows], cols)


def _reliability(tables: dict, key: str) -> list[str]:
    return [f"- {m}: " + "; ".join(f"{r['bin']}: stated {r['stated']:.2f}, observed {r['observed']:.2f} (n={r['n']})"
                                   for r in rows) for m, rows in tables.get(key, {}).items() if rows]


def fresh_lines(fresh: dict) -> list[str]:
    """False alarms on the fault-free logs of seeds no parameter was chosen on and no report was read on."""
    t = fresh["tables"]
    cols = ("vessel", "method", "fault_free_hours", "false_alarms_per_hour")
    rows = (list(t["by_condition"].get("vessel", []))
            + [{**r, "vessel": f"both, {r['sea']}"} for r in t["by_condition"].get("sea", [])]
            + [{**r, "vessel": "both"} for r in t["overall"]])
    seeds = " and ".join(map(str, FRESH_SEEDS))
    return ["", f"Fault-free logs of seeds {seeds} (`--subset fresh`), both vessels, 10 and 15 m/s, calm "
            f"and current, 6 h each (`benchmarks/results/fdi-fresh-only.json`, {fresh['meta']['date']}, "
            f"`{fresh['meta']['command']}`): no parameter was chosen on them and no false alarm of theirs was read "
            "before the choice (the `tune` and `report` subsets had fault-free logs of the OSV-83 only then).", "",
            *md_table(rows, cols)]


def trips_text(trips: dict | None, name: str = "fdi-trips-only.json") -> str:
    """The README's sentence on thrusters back within four minutes, from the trips subset's table."""
    if trips is None:
        return f"(`{name}` not made yet)"
    rows = {(r["method"], r["load"]): r for r in trips["tables"]["trips"] if r["down"] == "all"}
    night, night15 = rows[("default", "any")], rows[("default", "15 % or more")]
    incident = rows.get(("default, episodes of 60 s", "any"))
    said = (f"of {night['trips']} total losses of 60 to 240 s on fresh seeds (`{name}`, {trips['meta']['date']}, the "
            f"default of that day), the nightly run reported {night['episode']:.0%} as episodes and listed "
            f"{night['shorter_alarm_only']:.0%} more only as shorter alarms ({night['either']:.0%} in all; "
            f"{night15['either']:.0%} of the {night15['trips']} at 15 % load or more), the group right in "
            f"{night['group_right']:.0%} of them, with {night['unexplained_shorter_alarms_per_hour']:g} shorter "
            "alarms per hour that no failure explains")
    if incident is not None:
        said += f"; the incident pipeline's 60 s reported {incident['episode']:.0%} as episodes"
    return said


def trips_lines(trips: dict) -> list[str]:
    """Thrusters back within four minutes: reported as episodes, or listed as shorter alarms."""
    seeds = " and ".join(map(str, FRESH_SEEDS))
    rows = trips["tables"]["trips"]
    return ["", f"Thrusters that trip and are back after 60 to 240 s (`--subset trips`, total losses with onsets "
            f"anywhere in 1 h logs, seeds {seeds}, both vessels; `benchmarks/results/fdi-trips-only.json`, "
            f"{trips['meta']['date']}, `{trips['meta']['command']}`): no parameter was chosen on them. `episode`: "
            "reported as an episode; `shorter_alarm_only`: listed only among the summary's `transients` (over within "
            "the least episode length); `unexplained_shorter_alarms_per_hour`: shorter alarms no failure explains, "
            "over all of the subset's hours.", "", *md_table(rows, tuple(rows[0]))]


WINDOW_COLUMNS = ("variant", "false_alarms", "total_detected", "loss50_detected", "total_delay_median_s",
                  "total_delay_p95_s")


def window_lines(windows: dict) -> list[str]:
    """Longer windows and other bias memories, tried and not adopted."""
    rows = [{**r, **{f"ratio {k}": v for k, v in next(x for x in r["ratio"] if x["level"] == 1.0).items()
                     if k != "level"}} for r in windows["rows"]]
    ratio_cols = ("ratio fault_free_excursions", "ratio total_seen_120s", "ratio loss50_seen_600s")
    return ["", f"Tried, not adopted: longer windows and other bias memories (`{windows['command']}`, "
            f"`benchmarks/results/fdi-window-length.json`, {windows['date']}, tuning seeds: {windows['logs']} logs, "
            f"{windows['fault_free_log_hours']} h of them fault-free logs). Each is the default of that day "
            "(its windows alone, before the sequential test of a loss joined them) with that one change. "
            "The method's episodes, matched to the failures as in the tables above: false alarms, total and 50 % "
            "losses at 15 % load or more detected, delays of the total losses; and its window ratio before any "
            "confirmation at the limit (1.0), by the time a window ends: fault-free excursions, total losses seen "
            "within 120 s and 50 % losses within 600 s.", "", *md_table(rows, (*WINDOW_COLUMNS, *ratio_cols))]


LOSS_STATISTIC_COLUMNS = ("variant", "false_alarms", "false_alarms_per_hour", "total_seen", "total_median_delay_s",
                         "loss50_seen", "loss50_median_delay_s", "loss30_seen")


def loss_statistic_lines(probe: dict) -> list[str]:
    """Other inputs to the sequential test of a loss, tried and not adopted."""
    hours = probe["rows"][0]["fault_free_hours"]
    return ["", f"Tried, not adopted: other inputs to the sequential test of a loss (`{probe['command']}`, "
            f"`benchmarks/results/fdi-loss-statistic.json`, {probe['date']}, tuning seeds: {probe['logs']} logs, "
            f"{hours:g} h of fault-free 10-minute blocks). The test's statistic alone, before any confirmation, at "
            "`x ratio` times its median over the log: false alarms are fault-free blocks it crosses in, a failure at "
            "15 % load or more is seen if it crosses within 600 s of onset (the tool itself raises 2 false alarms in "
            "these logs at 6, after confirmation). The variants are said in the probe's docstring; '+' is the union "
            "of two tests' alarms.", "", *md_table(probe["rows"], LOSS_STATISTIC_COLUMNS), "",
            "None sees more at the false alarms the tool's test has at 6. Fitting the vessel file's errors out of "
            "the error on the log lowers the statistic's median more than its peaks (the fit takes up part of every "
            "command's movement, the noise that remains is the wave drift's), so the same ratio raises many more "
            "alarms; a slower test beside the fast one finds one or two more 50 % losses at two to three times the "
            "false alarms; smoothing the forces as the accelerations are finds one more 50 % loss here, and nothing "
            "more once the method confirms its alarms (`benchmarks/results/trials/fdi-tune-glr-smoothed-trial1.md`: "
            "the same detections and false alarms as the default on these seeds). With the wave drift taken out of "
            "the simulation the windows alone find 95 % of the 50 % losses (above): the misses are losses the drift "
            "hides, and none of these inputs to the test gets them back."]


DETECTABLE_COLUMNS = ("subset", "estimate", "severity", "failures", "predicted_detectable", "found_of_predicted",
                      "found_of_the_others")


def detectable_lines(probe: dict) -> list[str]:
    """Whether `detectable_loss` says which losses detection finds."""
    return ["", f"`detectable_loss` (half of it is a healthy thruster's standard error) against what detection found "
            f"(`{probe['command']}`, `benchmarks/results/health-detectable.json`, {probe['date']}): each failure with "
            "an onset in the log, at any load, is predicted detectable when the share of command it took is at "
            "least the failed thruster's `detectable_loss` in its own log's summary (and that is under 1, which "
            "says not even a total loss would be seen). Since 2026-12-15 that is the "
            "smaller of the windows' and the sequential test's (the test's: the median over onsets of the share "
            "whose loss takes its statistic to its limit within the horizon, noise left out); the windows' alone "
            "is what it was before.", "", *md_table(probe["rows"], DETECTABLE_COLUMNS)]


# The episode end of 2026-12-15's seventh change, per seed set: (results file, the rule before, the rule since).
# The tuning seeds were run before it, when `default` was the rule before.
EPISODE_END_RUNS = (
    ("tuning 1, 2 (chosen here)", "fdi-tune-standing-back.json", "default", "default, standing back ratio 1"),
    ("reporting 3, 4", "fdi-report-only.json", "default, standing back ratio 0.8",
     "default, sequential test memory 60 s, ratio 6"),
    ("7, 8", "fdi-unseen-standing-back.json", "default, standing back ratio 0.8",
     "default, sequential test memory 60 s, ratio 6"),
    ("9, 10", "fdi-unseen2-standing-back.json", "default, standing back ratio 0.8",
     "default, sequential test memory 60 s, ratio 6"),
)


def _alarm_count(row: dict) -> int:
    """False alarms of a method's overall row, a count."""
    return round(row["false_alarms_per_hour"] * row["fault_free_hours"])


def _alarms(row: dict) -> str:
    return str(_alarm_count(row))


def _alarm_pair(before: dict, since: dict) -> str:
    """False alarms of two overall rows of the same logs, before -> since, and the hours they were counted over."""
    return f"{_alarms(before)} -> {_alarms(since)} in {since['fault_free_hours']:.0f} h"


def _permanent_kept(doc: dict, method: str) -> tuple[int, int]:
    """Detected permanent failures whose episode lasted to the log's end, and all detected permanent failures."""
    kept = total = 0
    for c in doc["cases"]:
        if c["method"] != method or c.get("error"):
            continue
        for f, m in zip(c["failures"], c["matched"], strict=True):
            if m is not None and f["end_s"] is None:
                total += 1
                kept += m["ended_at_s"] is None
    return kept, total


def _permanent_pair(doc: dict, before: str, since: str) -> str:
    """Detected permanent failures kept as one episode, the method before -> since."""
    (k0, n0), (k1, n1) = _permanent_kept(doc, before), _permanent_kept(doc, since)
    return f"{k0} of {n0} -> {k1} of {n1}" if n0 or n1 else "-"


def _episode_end_row(seeds: str, name: str, doc: dict, before: str, since: str) -> dict:
    """One seed set's figures of the episode end, the rule before -> the rule since."""
    overall = {r["method"]: r for r in doc["tables"]["overall"]}
    b, a = overall[before], overall[since]
    return {"seeds": seeds, "permanent failures kept as one episode": _permanent_pair(doc, before, since),
            **{label: f"{_fmt(b[key])} -> {_fmt(a[key])}" for label, key in (
                ("recoveries ended within 120 s", "recovery_ended_within_120s"),
                ("of those judgeable", "judgeable_ended_within_120s"),
                ("repeats per failure", "repeats_per_failure"))},
            "false alarms": _alarm_pair(b, a),
            "detections": f"{round(b['detection_rate'] * b['failures'])} -> "
                          f"{round(a['detection_rate'] * a['failures'])} of {a['failures']}",
            "file": f"`{name}`"}


# The sequential test's memory and limit of 2026-12-15's eighth change, per seed set: (seeds, results file). Each file
# runs the default since (`default`) and before it (SEVENTH_DEFAULT) on the same logs.
GLR_MEMORY_RUNS = (
    ("tuning 1, 2 (the memory chosen here)", "fdi-tune-glr-memory.json"),
    ("reporting 3, 4", "fdi-report-only.json"),
    ("7, 8", "fdi-unseen-glr-memory.json"),
    ("9, 10", "fdi-unseen2-glr-memory.json"),
    ("fresh 5, 6 (fault-free)", "fdi-fresh-only.json"),
    ("trips 5, 6 (back within 4 min)", "fdi-trips-only.json"),
)
GLR_MEMORY_TUNING = ("fdi-tune-glr-memory.json", "fdi-tune-glr-memory2.json")


def _severity_rows(doc: dict, method: str) -> dict[str, dict]:
    return {r["severity"]: r for r in doc["tables"]["targets"] if r["method"] == method}


def _glr_memory_row(seeds: str, name: str, doc: dict, before: str, since: str) -> dict:
    """One seed set's figures, the test before -> since; thrusters at 15 % load or more where a severity is named."""
    overall = {r["method"]: r for r in doc["tables"]["overall"]}
    b, a = overall[before], overall[since]
    sb, sa = _severity_rows(doc, before), _severity_rows(doc, since)

    def pair(sev: str, key: str) -> str:
        if sev not in sa or sa[sev]["failures"] == 0:
            return "-"
        count = f" ({sa[sev]['failures']})" if key == "detection_rate" else ""
        return f"{_rate(sb[sev], key)} -> {_rate(sa[sev], key)}{count}"

    def overall_pair(key: str) -> str:
        return f"{_rate(b, key)} -> {_rate(a, key)}" if a["failures"] else "-"

    return {"seeds": seeds, "total losses found": pair("total", "detection_rate"),
            "their median delay (s)": pair("total", "delay_median_s"),
            "their p95 delay (s)": pair("total", "delay_p95_s"),
            "50 % losses": pair("loss50", "detection_rate"), "30 % losses": pair("loss30", "detection_rate"),
            "false alarms": _alarm_pair(b, a),
            "all failures found": overall_pair("detection_rate"), "group right (all)": overall_pair("group_accuracy"),
            "permanent failures kept as one episode": _permanent_pair(doc, before, since), "file": f"`{name}`"}


def glr_memory_lines(results: Path) -> list[str]:
    """The sequential test's memory and limit: the choice on the tuning seeds, then before -> since on every set."""
    before = SEVENTH_DEFAULT.name
    tuning = [doc for name in GLR_MEMORY_TUNING if (doc := optional_json(results / name)) is not None]
    choice = []
    for doc in tuning:
        for r in doc["tables"]["overall"]:
            if r["method"].startswith("dp warning") or any(c["method"] == r["method"] for c in choice):
                continue
            sev = _severity_rows(doc, r["method"])
            choice.append({"method": r["method"], "false alarms": f"{_alarms(r)} in {r['fault_free_hours']:.0f} h",
                           "all failures found": _rate(r, "detection_rate"),
                           "total losses >= 15 % load": _rate(sev["total"], "detection_rate"),
                           "median delay (s)": _fmt(sev["total"]["delay_median_s"]),
                           "p95 delay (s)": _fmt(sev["total"]["delay_p95_s"]),
                           "50 % losses": _rate(sev["loss50"], "detection_rate"),
                           "30 % losses": _rate(sev["loss30"], "detection_rate"),
                           "repeats per failure": _fmt(r["repeats_per_failure"])})
    rows = [_glr_memory_row(seeds, name, doc, before, "default") for seeds, name in GLR_MEMORY_RUNS
            if (doc := optional_json(results / name)) is not None
            and any(r["method"] == before for r in doc["tables"]["overall"])]
    out = []
    if choice:
        commands = "; ".join(f"`{d['meta']['command']}`" for d in tuning)
        out += [f"On the tuning seeds ({commands}; {tuning[0]['meta']['date']}), alarms dated as since the change, "
                "thrusters at 15 % load or more where a severity is named (`default`: memory 20 s, limit 4.5):", "",
                *md_table(choice, tuple(choice[0]))]
    if rows:
        out += ["", f"Before (`{before}`) -> since (`default`), each file running both on the same logs:", "",
                *md_table(rows, tuple(rows[0]))]
    return out


def episode_end_lines(results: Path) -> list[str]:
    """The rule before and since for an episode that stands, on every seed set it was run on."""
    rows = [_episode_end_row(seeds, name, doc, before, since) for seeds, name, before, since in EPISODE_END_RUNS
            if (doc := optional_json(results / name)) is not None]
    if not rows:
        return []
    return ["Each seed set's results file runs both rules on the same logs (the rule before: `default, standing back "
            "ratio 0.8`, the ratio a passing alarm is judged at; the tuning seeds' file was run before the change, "
            "when that was `default`; the other sets' since the eighth change, the rule since being the default of "
            "then, `default, sequential test memory 60 s, ratio 6`, with alarms dated as since that change):", "",
            *md_table(rows, tuple(rows[0]))]


DRIFT_ENVELOPE_RUNS = (("fdi-drift-envelope.json", "MCSimPython's own drift phases; centred means, no lags"),
                       ("fdi-drift-envelope-phase.json", "the drift on the first-order loads' phases; the method's "
                        "regressors and fit"))


def drift_envelope_lines(results: Path, runs=DRIFT_ENVELOPE_RUNS) -> list[str]:
    """The probe of a slow-drift regressor from the wave-frequency motion's envelope, each run of it: per vessel, the
    median over its fault-free logs of the held-out R^2 per axis and of the slow equation error's standard
    deviation."""
    rows, made = [], []
    for name, label in runs:
        probe = optional_json(results / name)
        if probe is None:
            continue
        meta = probe["meta"]
        made.append(f"`benchmarks/results/{name}` ({meta['date']}, `{meta['command']}`; slow: {meta['slow_s']:g} s, "
                    f"wave frequency: periods under {meta['wave_s']:g} s)")
        for vessel in dict.fromkeys(r["vessel"] for r in probe["rows"]):
            mine = [r for r in probe["rows"] if r["vessel"] == vessel]
            row = {"run": f"`{name}` ({label})", "vessel": vessel, "fault-free logs": len(mine)}
            for axis, unit, scale in (("surge", "kN", 1e3), ("sway", "kN", 1e3), ("yaw", "kN m", 1e3)):
                row[f"slow drift {axis} ({unit}, median std)"] = _fmt(float(np.median([r[f"drift_std_{axis}"]
                                                                                         for r in mine])) / scale)
                r2 = [r[f"r2_{axis}"] for r in mine]
                row[f"R^2 {axis}: median (lowest-highest)"] = f"{np.median(r2):.2f} ({min(r2):.2f} to {max(r2):.2f})"
            rows.append(row)
    if not rows:
        return ["(`fdi-drift-envelope*.json` not made yet)"]
    return [f"From {' and '.join(made)}:", "",
            *md_table(rows, tuple(rows[0]))]


def section(report: dict, tune: dict | None, ident: dict | None = None, true_wind: dict | None = None,
            fresh: dict | None = None, trips: dict | None = None, windows: dict | None = None,
            loss_statistic: dict | None = None, detectable: dict | None = None) -> str:
    """The block of docs/BENCHMARKS.md; `ident` and `true_wind` are the thruster-health identifiability results,
    `fresh` the fault-free logs of the `fresh` subset, `trips` the `trips` subset, `windows` the window-length
    probe, `loss_statistic` the probe of the sequential test's inputs."""
    t = report["tables"]
    lines = ["### Onsets anywhere, on a hull that is not its vessel file (issue 11)", "",
             f"From `benchmarks/results/fdi-report-only.json` ({report['meta']['date']}, "
             f"{report['meta']['cases']} logs, `{report['meta']['command']}`), written by "
             "`python -m benchmarks.fdi.docs`. Seeds 3 and 4: no parameter was chosen on them.", "",
             f"Thrusters carrying 15 % of their rating or more ({load_words(report)}):", "",
             *interval_table(t["targets"], TARGET_COLUMNS), "", "All failures, false alarms over every fault-free hour "
             "(before onsets, after recoveries and on the fault-free logs):", "",
             *interval_table(t["overall"], COLUMNS), "",
             "A method with many false alarms also \"detects\" failures it cannot see: at 5 false alarms an hour,"
             " one falls inside the 300 s after a given onset a third of the time, which is most of the paper's"
             " detections of thrusters at under 5 % load below."]
    if fresh is not None:
        lines += fresh_lines(fresh)
    if trips is not None:
        lines += trips_lines(trips)
    if windows is not None:
        lines += window_lines(windows)
    if loss_statistic is not None:
        lines += loss_statistic_lines(loss_statistic)
    for key, title in (("load", "load of the failed thruster (share of its rating)"),
                       ("lost force", "force lost (the failed thruster's command times its lost share)"),
                       ("kind", "kind of log")):
        rows = t["by_condition"].get(key, [])
        if rows:
            lines += ["", f"By {title}:", "", *interval_table(rows, (key, *COLUMNS[:8]))]
    if t.get("health"):
        lines += ["", "Thruster health (`thruster_health`, mean effectiveness over the log, relative to the healthy "
                  "thrust) against the truth, thrusters carrying 15 % of their rating or more; `within_0.1`: share "
                  "within 0.1 of the truth:", "", *md_table(t["health"], ("method", "thrusters", "n", "mae",
                                                                         "within_0.1"))]
        if detectable is not None:
            lines += detectable_lines(detectable)
        if ident is not None:
            d = ident
            fb, oe = d["summary"]["force balance"], d["summary"]["windowed output error"]
            lines += ["", "A thruster degraded before the log starts reads as healthy: one log in steady DP cannot "
                      "tell its missing force from wind coefficients and current. Measured by "
                      f"`{d['meta']['command']}` (`benchmarks/results/health-identifiability.json`, "
                      f"{d['meta']['cases']} tuning-seed logs): a force-balance regression puts the degraded groups at "
                      f"{fb['degraded_groups_mean_estimate']:.2f} and the healthy ones at "
                      f"{fb['healthy_groups_mean_estimate']:.2f}, a windowed output-error fit at "
                      f"{oe['degraded_groups_mean_estimate']:.2f} and {oe['healthy_groups_mean_estimate']:.2f} (true "
                      f"mean of the degraded groups {d['degraded_groups_mean_truth']:.2f}, of the healthy about 1): "
                      "healthy groups come out lower than degraded ones."]
        if ident is not None and true_wind is not None:
            fb, oe = true_wind["summary"]["force balance"], true_wind["summary"]["windowed output error"]
            lines[-1] += (f" Handed the simulator's true wind curves (`{true_wind['meta']['command']}`), the best a "
                          "stored "
                          f"profile could do, they give {fb['degraded_groups_mean_estimate']:.2f} / "
                          f"{fb['healthy_groups_mean_estimate']:.2f} and {oe['degraded_groups_mean_estimate']:.2f} / "
                          f"{oe['healthy_groups_mean_estimate']:.2f}: with the steady part left to the bias (the "
                          "current is unknown) and the closed loop biasing the rest, a better wind profile alone does "
                          "not reveal it. Only the steady force balance could, where the current is known (measured, "
                          "or nil) as well as the wind.")
    lines += ["", "Calibration of the stated probabilities, within the true group (p_i / p_group of its members):",
              "", *_reliability(t, "reliability_within_group"), "", "and across groups (each group's probability):",
              "", *_reliability(t, "reliability_across_groups")]
    if tune is not None:
        lines += ["", f"The same matrix on the tuning seeds 1 and 2 (`benchmarks/results/fdi-tune-only.json`, "
                  f"{tune['meta']['date']}), where the window length, step and robust envelope were chosen "
                  "(the sequential test's limit on the same seeds: `fdi-tune-glr.json`):", "",
                  *interval_table(tune["tables"]["targets"], TARGET_COLUMNS), "",
                  *interval_table(tune["tables"]["overall"], COLUMNS)]
    return "\n".join(lines)


# Issue 11's targets: (what, the target, where the figure is, its test). `where` is (table, severity or None, key):
# the reporting seeds' targets table (thrusters at 15 % load or more) by severity, or the overall table.
TARGETS = (
    ("total loss at >= 15 % load: detected", ">= 0.98", ("targets", "total", "detection_rate"), lambda v: v >= 0.98),
    ("...its median delay (s)", "<= 30", ("targets", "total", "delay_median_s"), lambda v: v <= 30.0),
    ("...its 95th percentile delay (s)", "<= 90", ("targets", "total", "delay_p95_s"), lambda v: v <= 90.0),
    ("50 % loss at >= 15 % load: detected", ">= 0.90", ("targets", "loss50", "detection_rate"), lambda v: v >= 0.9),
    ("30 % loss at >= 15 % load: detected", "reported", ("targets", "loss30", "detection_rate"), None),
    ("false alarms per fault-free hour (default: its test's limit set after reading them)", "<= 0.02",
     ("overall", None, "false_alarms_per_hour"), lambda v: v <= 0.02),
    ("group right, all detections", ">= 0.99", ("overall", None, "group_accuracy"), lambda v: v >= 0.99),
    ("named thruster right", ">= 0.90", ("overall", None, "named_right"), lambda v: v >= 0.9),
    ("wrong thruster stated at p >= 0.8", "0", ("overall", None, "wrong_at_p08"), lambda v: v == 0),
    ("effectiveness error (MAE)", "<= 0.10", ("overall", None, "effectiveness_mae"), lambda v: v <= 0.1),
)
HEALTH_TARGET = ("failed in the log (alone in its group)", "failed in the log (shares its group)", PAIR_MEAN,
                 "healthy (alone in its group)", "healthy (shares its group)")
UNTUNED_FALSE_ALARMS = ("fdi-unseen-glr-memory.json", "fdi-unseen2-glr-memory.json", "fdi-fresh-only.json")


def _verdict(value, test) -> str:
    if value is None:
        return "-"
    return "reported" if test is None else "met" if test(value) else "not met"


def scorecard_lines(report: dict, results: Path, methods: tuple[str, ...] = ("default", "paper")) -> list[str]:
    """Issue 11's targets against the reporting seeds' figures, per method, with whether each is met; the health
    target per kind of thruster (each thruster within 0.1 of the truth: met only where all are); false alarms also
    pooled over the seed sets no parameter was read on."""
    t = report["tables"]
    rows = {("targets", r["severity"], r["method"]): r for r in t["targets"]}
    rows |= {("overall", None, r["method"]): r for r in t["overall"]}
    head = "| target | required | " + " | ".join(f"{m} | met" for m in methods) + " |"
    out = [f"Issue 11's targets on the reporting seeds (`fdi-report-only.json`, {report['meta']['date']}):", "",
           head, "|" + "---|" * (2 + 2 * len(methods))]
    for what, required, (table, sev, key), test in TARGETS:
        cells = []
        for m in methods:
            v = rows.get((table, sev, m), {}).get(key)
            cells += [_fmt(v), _verdict(v, test)]
        out.append(f"| {what} | {required} | " + " | ".join(cells) + " |")
    health = {(r["method"], r["thrusters"]): r for r in t.get("health", [])}
    for kind in HEALTH_TARGET:
        cells = []
        for m in methods:
            h = health.get((m, kind))
            cells += (["-", "-"] if h is None else
                      [f"{_fmt(h['mae'])} off, {h['within_0.1']:.0%} within 0.1 ({h['n']})",
                       "met" if h["within_0.1"] == 1.0 else "not met"])  # met or not: no softer word
        out.append(f"| `thruster_health` at >= 15 % load, {kind} | within 0.1 | " + " | ".join(cells) + " |")
    pooled = [doc for name in UNTUNED_FALSE_ALARMS if (doc := optional_json(results / name)) is not None]
    if pooled:
        cells = []
        for m in methods:
            have = [r for doc in pooled for r in doc["tables"]["overall"] if r["method"] == m]
            count = sum(_alarm_count(r) for r in have)
            hours = sum(r["fault_free_hours"] for r in have)
            files = f"{len(have)} file{'s' if len(have) > 1 else ''}"
            cells += (["-", "-"] if not have else
                      [f"{count} in {hours:.0f} h ({files})", _verdict(count / hours, lambda v: v <= 0.02)])
        out.append("| false alarms, seeds 7/8, 9/10 and the fresh fault-free logs (no limit read on them) | <= 0.02 "
                   "per h | " + " | ".join(cells) + " |")
        out += ["", "Those files: " + ", ".join(f"`{name}`" for name in UNTUNED_FALSE_ALARMS) + " (a method not in "
                "one of them is counted over the others)."]
    return out


OUTSIDE_RUNS = (("fdi-outside-tune-baseline.json", "tuning seeds, the default of before 2026-12-21"),
                ("fdi-outside-tune-excursion.json", "tuning seeds, 2026-12-21"),
                ("fdi-outside-tune-learnt.json", "tuning seeds, 2026-12-21"),
                ("fdi-outside-tune-confirm.json", "tuning seeds, 2026-12-21"),
                ("fdi-outside-report-sealed.json", "sealed reporting seeds, run once, 2026-12-21"),
                ("fdi-outside-tune-glr-drift.json", "tuning seeds, 2026-12-22"),
                ("fdi-outside-tune-glr-drift2.json", "tuning seeds, 2026-12-22"),
                ("fdi-outside-tune-glr-slow.json", "tuning seeds, 2026-12-22"),
                ("fdi-outside-report2-sealed.json", "sealed reporting seeds, run once, 2026-12-22"),
                ("fdi-outside-tune-evidence-group.json", "tuning seeds, 2026-12-25"),
                ("fdi-outside-report3-sealed.json", "sealed reporting seeds, run once, 2026-12-25"),
                ("fdi-outside-tune-thrust-lag.json", "tuning seeds, 2026-12-25: a first-order thrust lag in the model, "
                 "tried and not kept (its code at commit 0e2a61b)"),
                ("fdi-outside-tune-drift-phase.json", "tuning seeds, 2026-12-25, the slow drift on the first-order "
                 "loads' phases from here on"),
                ("fdi-outside-tune-wave-drift.json", "tuning seeds, 2026-12-25"),
                ("fdi-outside-tune-ratios.json", "tuning seeds, 2026-12-25, the control of the wave drift's ratios"),
                ("fdi-outside-tune-wave-drift-r05.json", "tuning seeds, 2026-12-25"),
                ("fdi-outside-tune-wave-drift-surge.json", "tuning seeds, 2026-12-25"),
                ("fdi-outside-report4-sealed.json", "sealed reporting seeds, run once, 2026-12-25, on the fixed "
                 "drift phases"),
                ("fdi-outside-tune-wave-drift-adaptive.json", "tuning seeds, 2026-12-25"))
SEAS_RUNS = (("fdi-tune-seas-excursion.json", "tuning seeds, 2026-12-21"),
             ("fdi-tune-seas-learnt.json", "tuning seeds, 2026-12-21"),
             ("fdi-tune-seas-confirm.json", "tuning seeds, 2026-12-21"),
             ("fdi-tune-seas-glr-drift.json", "tuning seeds, 2026-12-22"),
             ("fdi-tune-seas-glr-slow.json", "tuning seeds, 2026-12-22"),
             ("fdi-tune-seas-evidence-group.json", "tuning seeds, 2026-12-25"),
             ("fdi-tune-seas-wave-drift.json", "tuning seeds, 2026-12-25"),
             ("fdi-tune-seas-wave-drift-surge.json", "tuning seeds, 2026-12-25"),
             ("fdi-tune-seas-wave-drift-adaptive.json", "tuning seeds, 2026-12-25"))
CALM_RUNS = (("fdi-tune-learnt.json", "tuning seeds, 2026-12-21"),
             ("fdi-tune-glr-drift.json", "tuning seeds, every second log, 2026-12-22"),
             ("fdi-tune-glr-slow.json", "tuning seeds, every second log, 2026-12-22"),
             ("fdi-tune-evidence-group.json", "tuning seeds, every second log, 2026-12-25"),
             ("fdi-calm-report-sealed.json", "sealed reporting seeds, run once, 2026-12-25"),
             ("fdi-calm-report2-sealed.json", "the next round's sealed reporting seeds, run once, 2026-12-25"),
             ("fdi-tune-wave-drift.json", "tuning seeds, every second log, 2026-12-25"),
             ("fdi-tune-wave-drift-surge.json", "tuning seeds, every second log, 2026-12-25"),
             ("fdi-tune-wave-drift-adaptive.json", "tuning seeds, every second log, 2026-12-25"))
# the README's outside targets: the sealed reporting runs, (file, method, what it is)
OUTSIDE_HEADLINE = (
    ("fdi-outside-report4-sealed.json", "default", "the default since 2026-12-25 (evidence needing a group), on the "
     "outside drift's fixed phases"),)
OUTSIDE_COLUMNS = ("run", "method", "vessel", "failures", "detected", "total >= 15 % load", "50 % >= 15 % load",
                   "delay median (s)", "off station within 300 s: an episode", "false alarms",
                   "false alarms per h")
EXCURSION_WITHIN_S = 300.0  # an excursion this soon after an onset is the failure's (the scoring's detection span)


def _severity(f: dict) -> str:
    """A failure's severity from the effectiveness of its command (the hull's thrust factor, 0.95 to 1.05, in it)."""
    e = f["effectiveness"]
    return "total" if e < 0.25 else "loss50" if 0.35 <= e < 0.65 else "loss30" if 0.65 <= e < 0.8 else "other"


def _failures(cases: list[dict]) -> list[tuple[dict, dict | None, float | None]]:
    """Every failure of the cases with the episode that matched it (None: missed) and its first excursion."""
    return [(f, m, x) for c in cases for f, m, x in zip(c["failures"], c["matched"], c["excursion_s"], strict=True)]


def _matched(fails, severity: str | None = None, off_station: bool = False) -> list[dict | None]:
    """The matches of the failures at 15 % load or more of a severity, or of those that went off station within
    EXCURSION_WITHIN_S of their onset, or of all of them."""
    if off_station:
        return [m for f, m, x in fails if x is not None and x - f["onset_s"] <= EXCURSION_WITHIN_S]
    if severity is None:
        return [m for _, m, _ in fails]
    return [m for f, m, _ in fails if (f["load"] or 0) >= 0.15 and _severity(f) == severity]


def held_off_station(cases: list[dict]) -> list[dict | None] | None:
    """The matches of the failures that went off station within EXCURSION_WITHIN_S of their onset after the vessel
    had held within 3 m / 3 deg for HELD_SPAN_S before it; None where the file does not record the hold."""
    if not cases or any("held_s" not in c for c in cases):
        return None
    return [m for c in cases for f, m, x, h in zip(c["failures"], c["matched"], c["excursion_s"], c["held_s"],
                                                    strict=True)
            if x is not None and x - f["onset_s"] <= EXCURSION_WITHIN_S and h >= HELD_SPAN_S]


def _found(matches: list) -> str:
    return share_text(sum(1 for m in matches if m), len(matches))


def _median_delay(fails, severity: str | None = None) -> float | None:
    delays = sorted(m["detected_at_s"] - f["onset_s"] for f, m, _ in fails
                    if m and (severity is None or ((f["load"] or 0) >= 0.15 and _severity(f) == severity)))
    return delays[len(delays) // 2] if delays else None


def _alarm_rate(cases: list[dict]) -> tuple[int, float, float, float]:
    """False alarms over every fault-free hour of the cases: count, hours and the rate's 95 % interval."""
    alarms, hours = sum(c["false_alarms"] for c in cases), sum(c.get("fault_free_hours") or 0.0 for c in cases)
    lo, hi = poisson_rate(alarms, hours) if hours else (float("nan"), float("nan"))
    return alarms, hours, lo, hi


def _outside_row(run: str, method: str, hull: str, cases: list[dict]) -> dict:
    fails = _failures(cases)
    alarms, hours, lo, hi = _alarm_rate(cases)
    delay = _median_delay(fails)
    return {"run": run, "method": method, "vessel": hull, "failures": len(fails),
            "detected": _found(_matched(fails)),
            "total >= 15 % load": _found(_matched(fails, "total")),
            "50 % >= 15 % load": _found(_matched(fails, "loss50")),
            "delay median (s)": "-" if delay is None else f"{delay:.0f}",
            "off station within 300 s: an episode": _found(_matched(fails, off_station=True)),
            "false alarms": f"{alarms} in {hours:.1f} h",
            "false alarms per h": f"{alarms / hours:.3f} ({lo:.3f}-{hi:.3f})" if hours else "-"}


def outside_lines(results: Path, runs=OUTSIDE_RUNS) -> list[str]:
    """Subsets in rough seas (the outside simulator's hulls, or the project's in `tune-seas`): per run, method and
    vessel, with 95 % intervals (Wilson for shares, exact Poisson for false alarms per fault-free hour)."""
    rows = []
    for name, run in runs:
        doc = optional_json(results / name)
        if doc is None:
            continue
        methods = [m for m in dict.fromkeys(c["method"] for c in doc["cases"]) if not m.startswith("dp warning")]
        for method in methods:
            for hull in dict.fromkeys(c["condition"]["vessel"] for c in doc["cases"]):
                cases = [c for c in doc["cases"] if c["method"] == method and c["condition"]["vessel"] == hull]
                rows.append(_outside_row(f"`{name}` ({run})", method, hull, cases))
    return md_table(rows, OUTSIDE_COLUMNS) if rows else ["(no results yet)"]


HULL_NAMES = {"csad": "CSAD", "gunnerus": "Gunnerus"}  # the outside hulls as the prose names them


def outside_hull_lines(results: Path, headline=None) -> list[str]:
    """The README's sentence on a sealed outside run: per hull, each headline method's losses found and false alarms
    over all its fault-free time (the rows of the outside table, in words)."""
    headline = OUTSIDE_HEADLINE if headline is None else headline
    name = headline[0][0]
    doc = optional_json(results / name)
    if doc is None:
        return ["(no sealed outside run yet)"]
    parts = []
    for hull in dict.fromkeys(c["condition"]["vessel"] for c in doc["cases"]):
        said = []
        for _name, method, _label in headline:
            cases = [c for c in doc["cases"] if c["method"] == method and c["condition"]["vessel"] == hull]
            fails = _failures(cases)
            alarms, hours, _lo, _hi = _alarm_rate(cases)
            found = sum(1 for m in _matched(fails) if m)
            said.append(f"`{method}` found {found} of {len(fails)} losses with {alarms} false alarm"
                        f"{'' if alarms == 1 else 's'} in {hours:.1f} h")
        parts.append(f"on {HULL_NAMES.get(hull, hull)}, " + "; ".join(said))
    return [f"On `{name}` ({doc['meta']['date']}, run once): " + "; ".join(parts) + ".", ""]


OUTSIDE_CALM_ENOUGH = ("Hs 1-2 m", "Hs 2-3 m", "Hs 3-4 m")  # issue 34's false-alarm target: seas up to Hs 4 m


def _every(what: str, matches: list) -> dict:
    """A target that every failure of `matches` be found."""
    k = sum(1 for m in matches if m)
    return {"target": what, "required": "every one", "measured": share_text(k, len(matches)),
            "met": met_text(k == len(matches))}


def outside_target_lines(results: Path, name: str, method: str = "default", label: str = "") -> list[str]:
    """Issue 34's targets on one outside results file, for one method: each with its 95 % interval and whether the
    point meets it (and whether the interval does)."""
    doc = optional_json(results / name)
    if doc is None:
        return ["(no outside results yet)"]
    cases = [c for c in doc["cases"] if c["method"] == method]
    fails = _failures(cases)
    alarms, hours, lo, hi = _alarm_rate([c for c in cases if c["condition"]["sea"] in OUTSIDE_CALM_ENOUGH])

    def share(label: str, sel: list, target: float) -> dict:
        return share_row(label, sum(1 for m in sel if m), len(sel), target)

    med = _median_delay(fails, "total")
    held = held_off_station(cases)  # None for files made before the benchmark recorded the hold before each onset
    back = [(f, m) for f, m, _ in fails if m and f.get("end_s") is not None]
    rows = [{"target": "false alarms per fault-free hour, Hs up to 4 m, all fault-free time",
             "required": "<= 0.02", "measured": f"{alarms} in {hours:.1f} h: {alarms / hours:.3f} "
             f"({lo:.3f}-{hi:.3f})" if hours else "-",
             "met": met_text(alarms / hours <= 0.02, hi <= 0.02) if hours else "-"},
            share("total loss at >= 15 % load: detected", _matched(fails, "total"), 0.98),
            {"target": "...its median delay (s)", "required": "<= 30", "measured": "-" if med is None else
             f"{med:.0f}", "met": "-" if med is None else met_text(med <= 30.0)},
            share("50 % loss at >= 15 % load: detected", _matched(fails, "loss50"), 0.90),
            _every("a failure with a >= 3 m or 3 deg excursion within 300 s: an episode",
                   _matched(fails, off_station=True)),
            *([] if held is None else [_every(f"...of those, after {HELD_SPAN_S:.0f} s within 3 m / 3 deg before "
                                              "the onset (the excursion the failure's, not the sea's)", held)]),
            share("recoveries: episode ended within 120 s of the thruster's return",
                  [m["ended_at_s"] is not None and abs(m["ended_at_s"] - f["end_s"]) <= 120.0 for f, m in back],
                  0.90)]
    head = [f"Issue 34's targets for {label + ' (' if label else ''}`{method}`{' in that file)' if label else ''} "
            f"on `{name}` ({doc['meta']['date']}, {doc['meta']['cases']} logs, both hulls; load: {load_words(doc)}; "
            "95 % intervals, Wilson and exact Poisson; \"interval: met\" where the whole interval meets "
            "the target):", ""]
    return head + md_table(rows, ("target", "required", "measured", "met"))


EPISODE_KINDS = ("episode-kinds-outside-tune.json", "episode-kinds-tune-seas-tune.json")  # episode_kinds.py's files


def episode_kind_lines(results: Path, files=EPISODE_KINDS) -> list[str]:
    """The default's episodes on tuning subsets by what they were (detection, repeat, false alarm), what raised them
    and what their isolation named: one row per subset, alarm and naming, a column per kind."""
    rows: dict[tuple[str, str, str], dict[str, int]] = {}
    for name in files:
        doc = optional_json(results / name)
        if doc is None:
            continue
        for r in doc["episodes"]:
            key = (f"`{r['subset']}` ({name}, {doc['meta']['date']})", r["alarm"], r["named"])
            rows.setdefault(key, {})[r["kind"]] = rows.get(key, {}).get(r["kind"], 0) + 1
    kinds = ("detection", "repeat", "false alarm")
    out = ["| subset | raised by | isolation named | " + " | ".join(kinds) + " |", "|---|---|---|---|---|---|"]
    for (subset, alarm, named), n in sorted(rows.items()):
        out.append(f"| {subset} | {alarm} | {named} | " + " | ".join(str(n.get(k, 0)) for k in kinds) + " |")
    return out


def sealed_lines() -> list[str]:
    """Every run of a sealed reporting set (benchmarks/results/sealed.json), with its commit and sha256."""
    from benchmarks.sealed import load

    doc = load()
    sets = [f"- `{n}`: seeds {', '.join(map(str, s['seeds']))}, drawn {s['drawn']} at commit {s['commit'][:10]}"
            for n, s in doc["sets"].items()]
    rows = [{"set": r["set"], "file": f"`{r['file']}`", "date": r["date"], "commit": r["commit"][:12],
             "sha256": r["sha256"][:16]} for r in doc["runs"]]
    return (sets or ["(no sealed set drawn yet)"]) + [""] + (md_table(rows, ("set", "file", "date", "commit", "sha256"))
                                                          if rows else ["(no run of a sealed set yet)"])


def _markers(name: str) -> tuple[str, str]:
    """A block's markers, or an inline figure's (a name `fig:...`: a figure inside a sentence of prose)."""
    if name.startswith("fig:"):
        return f"<!-- {name} -->", f"<!-- /{name} -->"
    return f"<!-- {name}:begin -->", f"<!-- {name}:end -->"


def _inner(name: str) -> str:
    """What stands between a block's markers (on lines of its own) or an inline figure's (in its sentence)."""
    return "(.*?)" if name.startswith("fig:") else "\n(.*?)\n"


def replace_block(path: Path, name: str, text: str) -> None:
    """Put `text` between the `name` markers of the file at `path`."""
    doc = path.read_text()
    begin, end = _markers(name)
    if begin not in doc:
        raise SystemExit(f"{path}: no {begin} marker")
    inner = text if name.startswith("fig:") else f"\n{text}\n"
    new = re.sub(re.escape(begin) + ".*?" + re.escape(end), lambda _: f"{begin}{inner}{end}", doc, flags=re.S)
    path.write_text(new)


def write_blocks(made: list[tuple[Path, str, str]]) -> int:
    """Write each (file, marker name, text) of a generator's `blocks`; 0, a command's exit status."""
    for path, name, text in made:
        replace_block(path, name, text)
    return 0


def current_block(path: Path, name: str) -> str | None:
    """What stands between the `name` markers of the file at `path` (None without them)."""
    begin, end = _markers(name)
    m = re.search(re.escape(begin) + _inner(name) + re.escape(end), path.read_text(), flags=re.S)
    return None if m is None else m.group(1)


def results_folder(doc: str, argv=None) -> Path:
    """The --results folder of a docs generator's command line (committed results by default)."""
    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--results", type=Path, default=RESULTS)
    return ap.parse_args(argv).results


def optional_json(path: Path):
    """A results file's content, or None where it has not been made."""
    return json.loads(path.read_text()) if path.exists() else None


# the sealed reporting runs of the project simulator in calm water, the latest round first: the README's calm
# headline and targets come from the first (whatever it shows: the rule is the latest round, fixed before its run),
# docs/BENCHMARKS.md shows each; (file, set, (method, what it is) of each targets table)
CALM_METHODS = (("default", "the default since 2026-12-25, evidence needing a group"), ("paper", "the paper's method"),
                ("default until 2026-12-25", "the default before it, on the same seeds"))
CALM_SEALED = (("fdi-calm-report2-sealed.json", "calm-report2", CALM_METHODS),
               ("fdi-calm-report-sealed.json", "calm-report", CALM_METHODS))


def calm_blocks(results: Path, runs=CALM_SEALED) -> tuple[str, list[str], str]:
    """The README's calm headline, its targets table and onset figure from the first sealed run of `runs`, and every
    targets table of every run for docs/BENCHMARKS.md (the README's first)."""
    from benchmarks.sealed import load

    docs = {file: optional_json(results / file) for file, _, _ in runs}
    name, set_name, _ = runs[0]
    doc = docs[name]
    if doc is None:
        return (f"(no run of the sealed set `{set_name}` yet)", ["(no run of a sealed calm set yet)"],
                f"(`{name}` not made yet)")
    tables = []
    for file, _, methods in runs:
        run = docs[file]
        tables += [] if run is None else ["\n".join(target_lines(run, file, m, label)) for m, label in methods
                                          if any(c["method"] == m for c in run["cases"])]
    lines = headline_lines(doc, name, load()["sets"][set_name], set_name)
    return "\n".join(lines), tables, onset_text(doc, name)


def blocks(results: Path) -> list[tuple[Path, str, str]]:
    """Every block this generator writes, as (file, marker name, text), from the results files in `results`."""
    report = json.loads((results / "fdi-report-only.json").read_text())
    benchmarks_md, readme = ROOT / "docs" / "BENCHMARKS.md", ROOT / "README.md"
    anywhere = section(report, optional_json(results / "fdi-tune-only.json"),
                       optional_json(results / "health-identifiability.json"),
                       optional_json(results / "health-identifiability-truewind.json"),
                       optional_json(results / "fdi-fresh-only.json"),
                       optional_json(results / "fdi-trips-only.json"),
                       optional_json(results / "fdi-window-length.json"),
                       optional_json(results / "fdi-loss-statistic.json"),
                       optional_json(results / "health-detectable.json"))
    targets = "\n".join(scorecard_lines(report, results))
    calm_headline, calm_targets, calm_onset = calm_blocks(results)
    outside = "\n".join(outside_hull_lines(results)) + "\n" + "\n\n".join(
        "\n".join(outside_target_lines(results, name, m, label)) for name, m, label in OUTSIDE_HEADLINE)
    return [(benchmarks_md, "fdi-anywhere", anywhere),
            (benchmarks_md, "fdi-episode-end", "\n".join(episode_end_lines(results))),
            (benchmarks_md, "fdi-glr-memory", "\n".join(glr_memory_lines(results))),
            (benchmarks_md, "fdi-targets", targets),
            (benchmarks_md, "fdi-outside", "\n".join(outside_lines(results))),
            (benchmarks_md, "sealed-runs", "\n".join(sealed_lines())),
            (benchmarks_md, "fdi-seas", "\n".join(outside_lines(results, SEAS_RUNS))),
            (benchmarks_md, "fdi-calm-check", "\n".join(outside_lines(results, CALM_RUNS))),
            (benchmarks_md, "fdi-episode-kinds", "\n".join(episode_kind_lines(results))),
            (benchmarks_md, "fdi-drift-envelope", "\n".join(drift_envelope_lines(results))),
            (readme, "fdi-outside-targets", outside),
            (readme, "fdi-headline", calm_headline),
            (benchmarks_md, "fdi-calm-sealed-targets", "\n\n".join(calm_targets)),
            (readme, "fdi-targets", calm_targets[0] + "\n\nThe paper's method and the default before 2026-12-25 on "
             "the same logs, and the earlier sealed calm run: `docs/BENCHMARKS.md`, \"The calm-water headline\"."),
            (readme, "fig:calm-onset", calm_onset),
            (readme, "fig:trips", trips_text(optional_json(results / "fdi-trips-only.json")))]


def main(argv=None) -> int:
    return write_blocks(blocks(results_folder(__doc__, argv)))


if __name__ == "__main__":
    raise SystemExit(main())
