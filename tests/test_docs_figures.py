"""Every generated figure in README.md and docs/BENCHMARKS.md is what its committed results files give: the
blocks between the generators' markers are rebuilt from benchmarks/results/ and compared with the docs as committed."""

import pytest

from benchmarks.capability import docs as capability_docs
from benchmarks.fdi import docs as fdi_docs
from benchmarks.fdi.docs import RESULTS, current_block
from benchmarks.fleet import docs as fleet_docs
from benchmarks.speed import docs as speed_docs

BLOCKS = [block for generator in (fdi_docs, speed_docs, fleet_docs, capability_docs)
          for block in generator.blocks(RESULTS)]


@pytest.mark.parametrize(("path", "name", "text"), BLOCKS, ids=[f"{p.name}:{n}" for p, n, _ in BLOCKS])
def test_generated_block_matches_its_results_files(path, name, text):
    committed = current_block(path, name)
    assert committed is not None, f"{path.name} has no {name} markers"
    assert committed == text, (f"{path.name}'s {name} block is not what benchmarks/results gives: run "
                               "python -m benchmarks.fdi.docs, benchmarks.speed.docs, benchmarks.fleet.docs and "
                               "benchmarks.capability.docs")


def test_scorecard_says_which_targets_are_met():
    lines = fdi_docs.scorecard_lines({"meta": {"date": "2026-12-16"}, "tables": {
        "targets": [{"method": "default", "severity": "total", "detection_rate": 0.97, "delay_median_s": 12.0,
                     "delay_p95_s": 95.0}],
        "overall": [{"method": "default", "false_alarms_per_hour": 0.01, "group_accuracy": 0.995,
                     "named_right": 0.8, "wrong_at_p08": 1, "effectiveness_mae": 0.05}]}}, RESULTS / "absent",
        methods=("default",))
    cells = [[c.strip() for c in line.strip("|").split("|")] for line in lines if line.startswith("| ")]
    rows = {c[0]: c for c in cells}
    assert rows["total loss at >= 15 % load: detected"][3] == "not met"
    assert rows["...its median delay (s)"][3] == "met"
    assert rows["...its 95th percentile delay (s)"][3] == "not met"
    assert rows["group right, all detections"][3] == "met"
    assert rows["named thruster right"][3] == "not met"
    assert rows["wrong thruster stated at p >= 0.8"][3] == "not met"
    assert rows["50 % loss at >= 15 % load: detected"][2:4] == ["-", "-"]


def test_intervals_are_wilsons_and_exact_poissons():
    from benchmarks.fdi.targets import poisson_rate, wilson

    assert wilson(44, 44)[0] == pytest.approx(0.9197, abs=1e-4)  # 44 of 44 found: at least 0.92
    assert wilson(0, 10) == pytest.approx((0.0, 0.2775), abs=1e-4)
    assert poisson_rate(4, 201.0) == pytest.approx((0.00542, 0.0510), abs=1e-4)  # the issue: 0.005-0.051
    assert poisson_rate(0, 100.0)[0] == 0.0


def test_the_targets_counts_are_the_results_files_own_rates():
    """targets.py counts from the stored cases what the file's tables state as rates: one scoring, two views."""
    import json

    from benchmarks.fdi.targets import method_metrics

    doc = json.loads((RESULTS / "fdi-report-only.json").read_text())
    for row in doc["tables"]["targets"]:
        m = method_metrics(doc["cases"], row["method"], row["severity"])
        assert (m.n_failures, m.detected / m.n_failures) == pytest.approx((row["failures"], row["detection_rate"]))
    for row in doc["tables"]["overall"]:
        m = method_metrics(doc["cases"], row["method"])
        assert m.fault_free_alarms / m.fault_free_hours == pytest.approx(row["false_alarms_per_hour"])
        if m.detected:
            assert m.group_right / m.detected == pytest.approx(row["group_accuracy"])


def test_a_stored_table_row_gets_intervals_from_its_own_denominators():
    """40 failures, 20 found, 18 of them in the right group, 5 naming a thruster, 4 rightly; 2 false alarms in
    100 fault-free hours: each share with the Wilson interval of its own count, the rate with the exact Poisson one."""
    row = {"failures": 40, "detection_rate": 0.5, "group_accuracy": 0.9, "thruster_named": 0.25, "named_right": 0.8,
           "false_alarms_per_hour": 0.02, "fault_free_hours": 100.0, "delay_median_s": 14.0}
    got = fdi_docs.with_intervals(row)
    assert got["detection_rate"] == "0.5 (0.35-0.65)"
    assert got["group_accuracy"] == "0.9 (0.70-0.97)"
    assert got["named_right"] == "0.8 (0.38-0.96)"
    assert got["false_alarms_per_hour"] == "0.02 (0.00242-0.0722)"
    assert got["delay_median_s"] == 14.0
    assert fdi_docs.with_intervals({"failures": 10, "detection_rate": 0.3, "named_right": 1.0})["named_right"] == 1.0


def test_a_speed_row_with_two_bare_reads_is_a_ratio_to_their_mean():
    """The speed table's anchor: where a row has a bare read after its measurements as well as before, both are
    shown and every ratio (and the 24 h targets' verdicts) is to their mean; a row with one is as it was."""
    stage = {"wall_s": 10.0, "peak_rss_mb": 300.0}
    row = {"hours": 24, "file_mb": 95.0, "bare": {"wall_s": 30.0, "messages": 2334962, "peak_rss_mb": 24.0},
           "bare_after": {"wall_s": 50.0, "messages": 2334962, "peak_rss_mb": 24.0},
           "stages": {"read": 4.0}, **{k: dict(stage) for k in speed_docs.STAGES}}
    row["analyze_full"]["wall_s"] = 15.0
    lines = speed_docs.later_lines({"date": "2026-12-25", "after": "x", "command": "c", "file": "f.json",
                                    "rows": [row]})
    cells = [c.strip() for c in next(line for line in lines if line.startswith("| 24 h")).strip("|").split("|")]
    assert cells[2] == "40.0 s (30.0 s before, 50.0 s after)" and cells[3] == "4.00 s (0.10x)"
    assert cells[4].startswith("0.25x") and cells[7].startswith("0.38x")
    verdicts = next(line for line in lines if line.startswith("Issue 39's targets"))
    assert "summary only 0.25x against <= 0.25x: met" in verdicts and "every output 0.38x" in verdicts
    alone = {k: v for k, v in row.items() if k != "bare_after"}
    cells = speed_docs._row(alone).strip("|").split("|")
    assert cells[2].strip() == "30.0 s" and cells[3].strip().startswith("0.33x")
