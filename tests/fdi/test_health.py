"""Thruster health over the voyage: against the simulator's truth, the raw log's commands and the contract."""

import json
import math

import numpy as np
import pytest
from mcap.reader import make_reader

from dpfdi_batch.fdi.health import window_detectable_loss
from dpfdi_batch.report.contract import summary_problems
from dpfdi_batch.runner import analyze_file

from ..conftest import sample_path, scenario_truth


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    out = tmp_path_factory.mktemp("health")
    return {stem: analyze_file(sample_path(stem), out, annotated=False)
            for stem in ("bow1_total", "fault_free", "bow_two_episodes")}


def _true_mean_effectiveness(stem: str, names, duration_s: float) -> dict[str, float]:
    """Each thruster's delivered share of command averaged over the log, from the scenario's failures."""
    t = np.arange(0.0, duration_s, 0.5)
    eff = {nm: np.ones_like(t) for nm in names}
    for f in scenario_truth(stem).get("failures", []):
        end = f.get("end_s", math.inf)
        eff[f["thruster"]][(t >= f["onset_s"]) & (t < end)] = f.get("effectiveness", 0.0)
    return {nm: float(e.mean()) for nm, e in eff.items()}


def _mean_abs_command(stem: str) -> np.ndarray:
    """Mean |command| per thruster straight from the log's messages (mcap's own reader, no resampling)."""
    with open(sample_path(stem), "rb") as fh:
        rows = [json.loads(m.data)["thrust"] for _s, _c, m in make_reader(fh).iter_messages(
            topics=["/thrusters/command"])]
    return np.abs(np.array(rows, dtype=float)).mean(axis=0)


def test_a_total_loss_lowers_its_groups_health_by_the_time_it_lasted(outputs, vessel):
    result = outputs["bow1_total"]
    health = result.summary["thruster_health"]
    truth = _true_mean_effectiveness("bow1_total", vessel.names, result.summary["duration_s"])
    assert set(health) == set(vessel.names)
    bow = [nm for nm, g in zip(vessel.names, vessel.groups, strict=True) if g == "bow"]
    # the close pair shares the loss between its two thrusters; their mean is the group's health
    ours = np.mean([health[nm]["effectiveness"] for nm in bow])
    assert abs(ours - np.mean([truth[nm] for nm in bow])) < 0.1, (ours, truth)
    for nm in vessel.names:
        if nm not in bow:
            assert health[nm]["effectiveness"] == pytest.approx(1.0, abs=0.02), (nm, health[nm])
    # through the log: healthy before the onset, the loss after it
    h = result.analysis.health
    t = result.analysis.voyage.t_s
    j = vessel.names.index("bow1")
    assert np.all(h.timeline[t < 1400.0] == 1.0)
    assert h.timeline[t > 1700.0, j].mean() < 0.6
    assert len(health["bow1"]["hourly_effectiveness"]) == math.ceil(result.summary["duration_s"] / 3600.0)


def test_load_is_the_logged_mean_command_over_the_rating(outputs, vessel):
    health = outputs["bow1_total"].summary["thruster_health"]
    expected = _mean_abs_command("bow1_total") / vessel.max_thrust_n
    got = np.array([health[nm]["load"] for nm in vessel.names])
    np.testing.assert_allclose(got, expected, rtol=0.02, atol=1e-3)


def test_a_fault_free_log_is_healthy_with_the_loss_it_could_have_missed(outputs, vessel):
    summary = outputs["fault_free"].summary
    health = summary["thruster_health"]
    for nm in vessel.names:
        h = health[nm]
        assert h["effectiveness"] == 1.0
        assert 0.0 < h["detectable_loss"] <= 1.0 and h["stderr"] == pytest.approx(h["detectable_loss"] / 2, abs=1e-3)
    loads = {nm: health[nm]["load"] for nm in vessel.names}
    busiest = max(loads, key=loads.get)
    idlest = min(loads, key=loads.get)
    # a thruster that carries more is watched more closely: a smaller loss of it would raise the alarm
    assert health[busiest]["detectable_loss"] < health[idlest]["detectable_loss"]
    assert "relative to the log's own calibration" in summary["thruster_health_basis"]


def test_health_is_in_the_contract_and_the_report(outputs):
    for stem, result in outputs.items():
        assert summary_problems(result.summary) == [], stem
    page = (outputs["bow_two_episodes"].summary_path.parent / "bow_two_episodes.report.html").read_text()
    assert "<h2>Thruster health</h2>" in page and "id='fig-health'" in page
    health = outputs["bow_two_episodes"].summary["thruster_health"]
    assert health["bow1"]["effectiveness"] < 0.95 and health["stern1"]["effectiveness"] == 1.0


def test_an_hour_not_judged_is_null_and_every_summary_is_strict_json(outputs):
    import numpy as _np

    from dpfdi_batch.fdi.health import ThrusterHealth

    h = ThrusterHealth(("a",), _np.ones(1), _np.full(1, 0.1), _np.full(1, 0.2), _np.full(1, 0.5),
                       _np.ones((4, 1)), _np.array([[_np.nan], [1.0]]))
    assert h.as_dict()["a"]["hourly_effectiveness"] == [None, 1.0]

    def no_constants(name):
        raise ValueError(f"{name} is not JSON")

    for result in outputs.values():
        json.loads(result.summary_path.read_text(), parse_constant=no_constants)


def test_the_loss_it_could_have_missed_counts_the_sequential_test(outputs, vessel):
    """Where the sequential tests run, a loss one of them would find counts as one detection would see:
    `detectable_loss` is the smallest of the windows' and each test's, and on the busiest thruster a test's is the
    smaller."""
    analysis = outputs["fault_free"].analysis
    windows = window_detectable_loss(analysis)
    cal = analysis.calibration
    fast = cal.loss.detectable_share(cal.loss_limit, analysis.voyage.valid)
    slow = cal.slow_loss.detectable_share(cal.slow_loss_limit, analysis.voyage.valid)
    test = np.minimum(fast, slow)
    got = analysis.health.detectable_loss
    np.testing.assert_allclose(got, np.minimum(windows, test))
    busiest = int(np.argmax(analysis.health.load))
    assert test[busiest] < windows[busiest] and got[busiest] < 0.4, (vessel.names[busiest], test, windows)
