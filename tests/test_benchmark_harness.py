"""The FDI benchmark's CI subset: the harness runs end to end, and the default method is not worse than the
paper's on detection rate and false alarms there. Nothing about timing is asserted."""

import json
from dataclasses import replace

import numpy as np

from benchmarks.fdi.matrix import matrix_case
from benchmarks.fdi.run import main
from dpfdi_batch.evaluation import TrueFailure, match
from dpfdi_batch.simulator import parse_scenario, resolve_vessel
from dpfdi_batch.simulator.run import simulate_run


def test_ci_subset_runs_and_default_is_not_worse_than_paper(tmp_path):
    assert main(["--subset", "ci", "--jobs", "2", "--data", str(tmp_path / "data"), "--results",
                 str(tmp_path / "results"), "--report", str(tmp_path / "report")]) == 0
    tables = json.loads((tmp_path / "results" / "fdi-ci.json").read_text())["tables"]
    rows = {r["method"]: r for r in tables["overall"]}
    assert set(rows) == {"paper", "default", "dp warning 3 m/3 deg"}
    assert rows["default"]["detection_rate"] >= rows["paper"]["detection_rate"]
    assert rows["default"]["false_alarms_per_hour"] <= rows["paper"]["false_alarms_per_hour"]
    assert rows["default"]["failures"] == 6 and rows["default"]["fault_free_hours"] > 1.4
    assert rows["default"]["repeats_per_failure"] <= 0.5
    assert (tmp_path / "report" / "fdi-ci.md").read_text().startswith("# FDI benchmark, subset `ci`")


def test_matching_rules():
    f = (TrueFailure("bow1", "bow", 1500.0, 1900.0, 0.0),)
    early = {"detected_at_s": 1400.0}
    right = {"detected_at_s": 1540.0}
    again = {"detected_at_s": 1700.0}
    late = {"detected_at_s": 2500.0}
    matched, false, repeats = match([early, right, again, late], f)
    assert matched == [right]
    assert false == 2  # before the onset and long after the end
    assert repeats == 1  # the one during the failure reports it again
    matched, false, repeats = match([{"detected_at_s": 1850.0}], (TrueFailure("bow1", "bow", 1500.0, None, 0.0),))
    assert matched == [None] and false == 0 and repeats == 1


def test_episode_ends_are_scored_against_recoveries():
    """A recovered failure whose episode ended 30 s late ended on time; one still going at the log's end did not;
    a permanent failure whose episode ended did not stay one episode; a recovery 150 s before the log's end is
    counted, but not among those the log leaves time to judge."""
    from dpfdi_batch.evaluation import CaseResult, Metrics

    def episode(detected, ended):
        return {"detected_at_s": detected, "ended_at_s": ended, "thruster": "bow1", "group": "bow",
                "probabilities": {"bow1": 1.0}, "effectiveness": 0.0}

    failures = (TrueFailure("bow1", "bow", 100.0, 500.0, 0.0), TrueFailure("bow1", "bow", 1000.0, 1400.0, 0.0),
                TrueFailure("bow1", "bow", 2000.0, None, 0.0), TrueFailure("bow1", "bow", 3000.0, 3450.0, 0.0))
    matched = (episode(120.0, 530.0), episode(1020.0, None), episode(2020.0, 2500.0), episode(3020.0, None))
    metrics = Metrics("m")
    metrics.add(CaseResult("c", "m", {}, 1.0, failures, matched, 0))
    row = metrics.row()
    assert row["recovery_end_error_median_s"] == 30.0
    assert row["recovery_ended_within_120s"] == 1 / 3
    assert row["recoveries_judgeable"] == 2
    assert row["judgeable_ended_within_120s"] == 0.5
    assert row["permanent_one_episode"] == 0.0


def test_the_no_drift_ablation_changes_the_wave_drift_alone():
    """`tune-nodrift` is the tuning subset with the simulated wave-drift force at nothing and every other draw the
    same: the wind a log measures is identical, the vessel's motion is not (the drift moved it)."""
    base = matrix_case("tune", "osv83-any-bow1-total-w10-calm-s1")
    ablated = matrix_case("tune-nodrift", "osv83-any-bow1-total-w10-calm-s1-nodrift")
    vessel, _ = resolve_vessel(base.vessel)
    runs = [simulate_run(replace(parse_scenario(c.doc, c.name), duration_s=600.0), vessel) for c in (base, ablated)]
    assert parse_scenario(ablated.doc, ablated.name).drift_force_std_n == (0.0, 0.0, 0.0)
    np.testing.assert_array_equal(runs[0].wind_speed, runs[1].wind_speed)
    np.testing.assert_array_equal(runs[0].wind_from, runs[1].wind_from)
    assert np.abs(runs[0].eta[:, :2] - runs[1].eta[:, :2]).max() > 0.1  # metres: the drift moved the vessel


def test_how_long_the_vessel_held_station_before_an_onset():
    """held_within: the seconds before an onset the pose stayed within 3 m / 3 deg without a break, up to 600 s:
    what tells an excursion the failure caused from one the sea makes anyway."""
    from dpfdi_batch.evaluation import first_excursion, held_within

    t = np.arange(0.0, 2000.0, 0.5)
    eta = np.zeros((len(t), 3))
    eta[(t >= 700.0) & (t < 710.0), 0] = 4.0  # 4 m off from 700 to 710 s
    eta[t >= 1500.0, 2] = np.deg2rad(5.0)  # 5 deg off from 1500 s
    sp = np.zeros_like(eta)
    assert held_within(t, eta, sp, 1000.0) == 290.5  # since the last sample off, at 709.5 s
    assert held_within(t, eta, sp, 1400.0) == 600.0  # the whole span looked back over
    assert held_within(t, eta, sp, 200.0) == 200.0  # the log's start bounds it
    assert held_within(t, eta, sp, 1600.0) == 0.5
    assert first_excursion(t, eta, sp, 1000.0) == 1500.0


def test_a_failures_load_is_its_command_before_the_onset_not_the_wound_up_one_after():
    """The DP winds a failed thruster's command up after the onset: 10 % of its rating before, 40 % after. The load
    that bins a failure is the 600 s before (10 %), the one after kept beside it; a log that begins with the failure
    takes its first 600 s."""
    from types import SimpleNamespace

    from benchmarks.fdi.run import true_failures

    t = np.arange(0.0, 3600.0, 0.5)
    thrust = np.full((len(t), 2), 50e3)
    thrust[:, 0] = np.where(t < 1800.0, 10e3, 40e3)
    vessel = SimpleNamespace(names=("bow", "main"), groups=("bow", "main"), max_thrust_n=np.array([100e3, 200e3]))
    truth = SimpleNamespace(thrust_factor_array=lambda n: np.ones(n))
    voyage = SimpleNamespace(t_s=t, thrust=thrust)
    case = SimpleNamespace(doc={"failures": [{"thruster": "bow", "onset_s": 1800.0, "effectiveness": 0.0},
                                             {"thruster": "main", "onset_s": 0.0, "effectiveness": 0.5}]})
    loss, start = true_failures(case, vessel, truth, voyage)
    assert loss.load == 0.1 and loss.load_after == 0.4
    assert loss.lost_force_n == 10e3 and loss.lost_share == 10e3 / 60e3
    assert start.from_start and start.load == 0.25 and start.lost_force_n == 25e3
