"""The project's own contract check (schemas/dpfdi.Summary.json plus the rules a schema cannot state) finds
what the contract forbids, and agrees with the team's checker where that is beside the clone."""

import copy
import json
import subprocess
import sys

import pytest

from dpfdi_batch.fdi.detection import ALARMS
from dpfdi_batch.report.contract import summary_problems

from ..conftest import SHARED

GOOD = {
    "format": "dpfdi.summary/1", "input": "voyage.mcap", "vessel": "OSV-83", "start_ns": 1700000000000000000,
    "duration_s": 3600.0, "status": "ok", "threshold": {"k": 1.0, "mu": 0.0, "sigma": 0.0, "delta": 0.0},
    "episodes": [{"detected_at_s": 531.4, "ended_at_s": 700.0, "thruster": "bow1", "group": "bow",
                  "probabilities": {"bow1": 0.6, "bow2": 0.4}, "effectiveness": 0.02,
                  "onset_s": 520.0, "onset_interval_s": [510.0, 531.4]}],
    "thruster_health": {"bow1": {"effectiveness": 0.97, "stderr": 0.03, "load": 0.22}},
}


def _broken(path, value):
    doc = copy.deepcopy(GOOD)
    *parents, last = path
    target = doc
    for k in parents:
        target = target[k]
    if value is KeyError:
        del target[last]
    else:
        target[last] = value
    return doc


BAD = {
    "missing start_ns": (("start_ns",), KeyError),
    "start_ns a float": (("start_ns",), 1.5e18),
    "wrong format": (("format",), "dpfdi.summary/2"),
    "unknown status": (("status",), "fine"),
    "degraded without warnings": (("status",), "degraded"),
    "threshold without delta": (("threshold", "delta"), KeyError),
    "probabilities sum to 0.9": (("episodes", 0, "probabilities"), {"bow1": 0.5, "bow2": 0.4}),
    "thruster not among probabilities": (("episodes", 0, "thruster"), "stern1"),
    "ended_at_s missing": (("episodes", 0, "ended_at_s"), KeyError),
    "onset after detection": (("episodes", 0, "onset_s"), 600.0),
    "health implausible": (("thruster_health", "bow1", "effectiveness"), 3.0),
    "negative stderr": (("thruster_health", "bow1", "stderr"), -0.1),
}


def test_a_conforming_summary_has_no_problems():
    assert summary_problems(GOOD) == []


@pytest.mark.parametrize("case", BAD, ids=list(BAD))
def test_each_breach_is_named(case):
    path, value = BAD[case]
    problems = summary_problems(_broken(path, value))
    assert problems, case


def test_an_episode_says_what_raised_it_in_words_the_schema_knows():
    for alarm in ALARMS:
        assert summary_problems(_broken(("episodes", 0, "alarm"), alarm)) == []
    assert summary_problems(_broken(("episodes", 0, "alarm"), "a hunch"))  # not one of the tool's alarms


@pytest.mark.skipif(not (SHARED / "tools" / "check_summary.py").is_file(),
                    reason="the team's checker is not beside this clone (the project's own check runs regardless)")
@pytest.mark.parametrize("case", [None, *BAD], ids=["good", *BAD])
def test_agrees_with_the_teams_checker(case, tmp_path):
    doc = GOOD if case is None else _broken(*BAD[case])
    path = tmp_path / "x.summary.json"
    path.write_text(json.dumps(doc))
    theirs = subprocess.run([sys.executable, str(SHARED / "tools" / "check_summary.py"), str(path)],
                            capture_output=True, text=True).returncode
    assert (theirs == 0) == (summary_problems(doc) == [])
