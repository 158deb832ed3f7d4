"""Sealed reporting sets (benchmarks/sealed.py): every recorded run of one is still the file it was."""

from benchmarks.fdi.matrix import FRESH_SEEDS, OUTSIDE_TUNING_SEEDS, REPORTING_SEEDS, TUNING_SEEDS, UNSEEN_SEEDS
from benchmarks.sealed import ROOT, load, sha256


def test_every_recorded_reporting_run_is_there_as_it_was_recorded():
    doc = load()
    for run in doc["runs"]:
        path = ROOT / run["file"]
        assert path.is_file(), f"{run['file']} is listed as a run of {run['set']} but is missing"
        assert sha256(path) == run["sha256"], f"{run['file']} differs from the run recorded (a rerun is a new file)"
        assert run["set"] in doc["sets"]


def test_sealed_seeds_are_not_tuning_seeds():
    for name, s in load()["sets"].items():
        if name.startswith("outside"):
            assert not set(s["seeds"]) & set(OUTSIDE_TUNING_SEEDS)
        else:  # the project simulator's: no seed any other subset uses
            used = {*TUNING_SEEDS, *REPORTING_SEEDS, *FRESH_SEEDS, *(x for v in UNSEEN_SEEDS.values() for x in v)}
            assert not set(s["seeds"]) & used, name
