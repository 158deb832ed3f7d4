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
