"""Issue 11's targets counted from a results file's cases, each rate with its 95 % interval (Wilson for shares,
exact Poisson for false alarms per fault-free hour), and met or not met by its point (and by its whole interval).

The counts come from the scoring's own `Metrics` over the stored cases (the same filter as the results file's
`targets` table: failures whose thruster carried 15 % of its rating or more in the 600 s before onset), so a table
here and the file's tables cannot disagree on a count.
"""

from __future__ import annotations

from collections.abc import Callable

from dpfdi_batch.evaluation import Metrics

from .run import _fmt, _result, health_table, md_table, replace_failures

TARGET_LOAD = 0.15  # a failure's thruster at this share of its rating or more before onset: in the targets


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson's 95 % interval of a proportion k / n."""
    if n == 0:
        return (float("nan"), float("nan"))
    p = k / n
    c = (p + z * z / (2 * n)) / (1 + z * z / n)
    h = z * ((p * (1 - p) + z * z / (4 * n)) / n) ** 0.5 / (1 + z * z / n)
    return (max(0.0, c - h), min(1.0, c + h))


def poisson_rate(k: int, hours: float) -> tuple[float, float]:
    """The exact (Garwood) 95 % interval of a rate of k events in `hours`."""
    from scipy.stats import chi2

    lo = 0.0 if k == 0 else chi2.ppf(0.025, 2 * k) / 2
    return (lo / hours, chi2.ppf(0.975, 2 * k + 2) / 2 / hours)


def share_text(k: int, n: int) -> str:
    """`k of n (p, lo-hi)`, the share with its Wilson interval."""
    if not n:
        return "-"
    lo, hi = wilson(k, n)
    return f"{k} of {n} ({k / n:.2f}, {lo:.2f}-{hi:.2f})"


def method_metrics(cases: list[dict], method: str, severity: str | None = None) -> Metrics:
    """The scoring's counts of one method over the cases: every failure and fault-free hour, or (with `severity`)
    only the failures of that severity at TARGET_LOAD or more."""
    agg = Metrics(method)
    for d in cases:
        if d["method"] != method:
            continue
        r = _result(d)
        if severity is None:
            agg.add(r)
        elif r.condition.get("severity") == severity:
            keep = [i for i, f in enumerate(r.failures) if f.load is not None and f.load >= TARGET_LOAD]
            if keep:
                agg.add(replace_failures(r, keep))
    return agg


def met_text(point_ok: bool, interval_ok: bool | None = None) -> str:
    said = "met" if point_ok else "not met"
    return said if interval_ok is None else f"{said} (interval: {'met' if interval_ok else 'not met'})"


def share_row(what: str, k: int, n: int, target: float | None) -> dict:
    """A share's row: at least `target` (None: reported only)."""
    if not n:
        return {"target": what, "required": "-" if target is None else f">= {target:g}", "measured": "-", "met": "-"}
    if target is None:
        return {"target": what, "required": "reported", "measured": share_text(k, n), "met": "reported"}
    return {"target": what, "required": f">= {target:g}", "measured": share_text(k, n),
            "met": met_text(k / n >= target, wilson(k, n)[0] >= target)}


def _value_row(what: str, required: str, value: float | None, ok: Callable[[float], bool], note: str = "") -> dict:
    if value is None:
        return {"target": what, "required": required, "measured": "-", "met": "-"}
    return {"target": what, "required": required, "measured": _fmt(value) + note, "met": met_text(ok(value))}


def detection_rows(cases: list[dict], method: str) -> list[dict]:
    """Detection by severity at TARGET_LOAD or more, with the total loss's delays."""
    tot = method_metrics(cases, method, "total")
    row = tot.row()
    return [share_row("total loss at >= 15 % load: detected", tot.detected, tot.n_failures, 0.98),
            _value_row("...its median delay (s)", "<= 30", row["delay_median_s"], lambda v: v <= 30.0),
            _value_row("...its 95th percentile delay (s)", "<= 90", row["delay_p95_s"], lambda v: v <= 90.0),
            *(share_row(f"{pct} % loss at >= 15 % load: detected", (m := method_metrics(cases, method, sev)).detected,
                         m.n_failures, target)
              for pct, sev, target in ((50, "loss50", 0.90), (30, "loss30", None)))]


def verdict_rows(cases: list[dict], method: str) -> list[dict]:
    """False alarms over every fault-free hour, and what the detections said (all failures of every load)."""
    m = method_metrics(cases, method)
    hours, alarms = m.fault_free_hours, m.fault_free_alarms
    lo, hi = poisson_rate(alarms, hours) if hours else (float("nan"), float("nan"))
    mae = m.row()["effectiveness_mae"]
    return [{"target": "false alarms per fault-free hour, all fault-free time", "required": "<= 0.02",
             "measured": f"{alarms} in {hours:.1f} h: {alarms / hours:.4f} ({lo:.4f}-{hi:.4f})" if hours else "-",
             "met": met_text(alarms / hours <= 0.02, hi <= 0.02) if hours else "-"},
            share_row("group right, all detections", m.group_right, m.detected, 0.99),
            share_row("a thruster named, all detections", m.thruster_named, m.detected, None),
            share_row("named thruster right, where one is named", m.thruster_right, m.thruster_named, 0.90),
            share_row("named thruster right, all detections", m.thruster_right, m.detected, None),
            _value_row("wrong thruster stated at p >= 0.8", "0", float(m.confident_wrong), lambda v: v == 0),
            _value_row("effectiveness error (MAE)", "<= 0.10", mae, lambda v: v <= 0.1,
                       f" ({len(m.eff_errors)} estimates)")]


def health_rows(cases: list[dict], method: str) -> list[dict]:
    """`thruster_health` within 0.1 of the truth, per kind of thruster (met only where every one is)."""
    rows = []
    for h in health_table([_result(d) for d in cases if d["method"] == method], [method]):
        k = round(h["within_0.1"] * h["n"])
        lo, hi = wilson(k, h["n"])
        rows.append({"target": f"`thruster_health` at >= 15 % load, {h['thrusters']}", "required": "within 0.1",
                     "measured": f"{_fmt(h['mae'])} off; {k} of {h['n']} within 0.1 ({lo:.2f}-{hi:.2f})",
                     "met": met_text(k == h["n"])})
    return rows


def load_words(doc: dict) -> str:
    """How a results file measured a failure's load (files made before 2026-12-25's change say nothing: 60 s after
    onset, when the DP had already wound the failed thruster's command up)."""
    return doc["meta"].get("load", "mean |command| over the 60 s after onset")


def target_lines(doc: dict, name: str, method: str, label: str) -> list[str]:
    """Issue 11's targets for one method of a results file, with intervals."""
    cases = doc["cases"]
    rows = detection_rows(cases, method) + verdict_rows(cases, method) + health_rows(cases, method)
    head = [f"Issue 11's targets for {label} (`{method}` in that file) on `{name}` ({doc['meta']['date']}, "
            f"{doc['meta']['cases']} logs; load: {load_words(doc)}; 95 % intervals, Wilson and exact Poisson; "
            "\"interval: met\" where the whole interval meets the target):", ""]
    return head + md_table(rows, ("target", "required", "measured", "met"))


HEADLINE_METHODS = ("default", "paper", "dp warning 3 m/3 deg")  # the README's rows; every variant is in BENCHMARKS


def headline_row(cases: list[dict], method: str) -> str:
    tot, half, every = (method_metrics(cases, method, s) for s in ("total", "loss50", None))
    delay = tot.row()["delay_median_s"]
    hours, alarms = every.fault_free_hours, every.fault_free_alarms
    lo, hi = poisson_rate(alarms, hours)
    return (f"| {method} | {share_text(tot.detected, tot.n_failures)} | "
            f"{'-' if delay is None else f'{delay:.1f} s'} | {share_text(half.detected, half.n_failures)} | "
            f"{alarms} in {hours:.0f} h: {alarms / hours:.4f} ({lo:.4f}-{hi:.4f}) | "
            f"{share_text(every.group_right, every.detected)} |")


def headline_lines(doc: dict, name: str, sealed_set: dict, set_name: str) -> list[str]:
    """The README's calm-water headline: a sealed run's detection, delay, false alarms and group, with intervals."""
    methods = [m for m in HEADLINE_METHODS if any(c["method"] == m for c in doc["cases"])]
    seeds = " and ".join(map(str, sealed_set["seeds"]))
    return [f"Measured in calm water on the project simulator's sealed reporting set `{set_name}` (seeds {seeds}, "
            f"drawn {sealed_set['drawn']} after the round's choices were made on the tuning seeds, run once: "
            f"`{name}`, {doc['meta']['date']}; {doc['meta']['cases']} simulated logs, onsets anywhere, hull and "
            f"controller off the vessel file; a failure's load: {load_words(doc)}; 95 % intervals, Wilson and "
            "exact Poisson):", "",
            "| method | total loss, load >= 15 %: detected | its median delay | 50 % loss, load >= 15 %: detected | "
            "false alarms per fault-free hour | group right (all detections) |", "|---|---|---|---|---|---|",
            *(headline_row(doc["cases"], m) for m in methods), "",
            "The earlier reporting seeds 3 and 4, run again after changes (so not sealed), and the variants of the "
            "default are in `docs/BENCHMARKS.md` (\"Onsets anywhere\")."]


def onset_text(doc: dict, name: str, method: str = "default") -> str:
    """The onset estimate's error and coverage on a run, for a sentence of the README."""
    m = method_metrics(doc["cases"], method)
    k, n = sum(m.onset_inside), len(m.onset_inside)
    if not n:
        return f"`{name}` has no onset estimate of `{method}`"
    errors = sorted(m.onset_errors)
    lo, hi = wilson(k, n)
    return (f"on `{name}` the median onset error is {errors[len(errors) // 2]:.1f} s and {k} of {n} true onsets "
            f"({k / n:.0%}, {lo:.0%}-{hi:.0%}) lie in the interval")
