"""Detection and isolation against the simulator's truth, on every sample log, through the real CLI."""

import json
import subprocess
import sys
from dataclasses import replace
from functools import cache

import numpy as np
import pytest
from typer.testing import CliRunner

from dpfdi_batch.cli import app
from dpfdi_batch.evaluation import MATCH_WINDOW_S, TrueFailure, match
from dpfdi_batch.fdi.analysis import analyze_voyage
from dpfdi_batch.fdi.methods import METHODS, check_config, method_from_parameters
from dpfdi_batch.report.contract import summary_problems
from dpfdi_batch.resources import scenario_path
from dpfdi_batch.runner import analyze_file, load_voyage
from dpfdi_batch.simulator import load_scenario, resolve_vessel
from dpfdi_batch.simulator.samples import SAMPLES

from .conftest import ROOT, SHARED, sample_path, scenario_truth

runner = CliRunner()
DETECTION_DELAY_MAX_S = MATCH_WINDOW_S  # the benchmark's detection window


@cache
def _summary(stem: str, method: str, out: str) -> dict:
    return analyze_file(sample_path(stem), __import__("pathlib").Path(out), method=method).summary


@pytest.fixture(scope="module")
def outdir(tmp_path_factory):
    return str(tmp_path_factory.mktemp("out"))


# What the default method is known to get wrong on the sample logs (measured, see docs/LIMITS.md), each the one
# check it fails; every other check still runs on these logs, and nothing of another group may be reported.
KNOWN_MISSES = {
    "stern2_total": "the stern pair carries little of its rating, so the vessel hardly moves",
    "bow1_degraded_from_start": "no onset in the log, and a thruster degraded before it starts cannot be told from "
                                "the wind and current in steady DP (benchmarks/health/identifiability.py)",
}


@pytest.mark.parametrize("sample", SAMPLES, ids=lambda s: s.stem)
def test_default_method_finds_the_true_episodes(sample, outdir):
    summary = _summary(sample.stem, "default", outdir)
    truth = scenario_truth(sample.stem)
    vessel, _ = resolve_vessel(truth["scenario"].get("vessel", "osv83"))
    groups = dict(zip(vessel.names, vessel.groups, strict=True))
    failures = [TrueFailure(f["thruster"], groups[f["thruster"]], f["onset_s"], f.get("end_s"),
                            f.get("effectiveness", 0.0)) for f in truth.get("failures", [])]
    episodes = summary["episodes"]
    matched, false_alarms, _repeats = match(episodes, failures)
    assert false_alarms == 0, episodes
    assert {e["group"] for e in episodes} <= {f.group for f in failures}, episodes  # repeats: the same failure
    for ep, f in zip(matched, failures, strict=True):
        if ep is None:
            assert sample.stem in KNOWN_MISSES, f"{f} not found: {episodes}"
            continue
        assert f.onset_s <= ep["detected_at_s"] <= f.onset_s + DETECTION_DELAY_MAX_S
        assert ep["onset_s"] <= ep["detected_at_s"] and ep["onset_interval_s"][0] <= ep["onset_s"]
        assert ep["group"] == f.group
        assert ep["thruster"] in (f.thruster, None)  # named only when the data support it
        if vessel.groups.count(f.group) == 1:  # alone in its group (the PSV-5's stern): the verdict names it
            assert ep["thruster"] == f.thruster and ep["probabilities"][f.thruster] >= 0.6
        if ep["thruster"] is None:
            assert ep["group_probability"] > 0.9
        assert sum(ep["probabilities"].values()) == pytest.approx(1.0, abs=1e-5)
        assert ep["effectiveness"] == pytest.approx(f.effectiveness, abs=0.3)
        if f.end_s is not None:
            assert ep["ended_at_s"] == pytest.approx(f.end_s, abs=120.0)


def test_the_reserve_after_a_loss_is_in_the_summary_and_the_verdict(outdir):
    """A main lost: the thrusters left hold less of the load of the moment than the intact set, still more than
    it (the sample's weather is moderate); over the log, the worst single failure lies below the intact set."""
    from dpfdi_batch.report.summary import verdict_text

    summary = _summary("main_port_total", "default", outdir)
    (ep,) = summary["episodes"]
    assert ep["reserve_after_lost"] == "main_port"
    assert 1.0 < ep["reserve_after"] < ep["reserve_before"]
    reserve = summary["reserve"]
    assert reserve["worst_single_failure"]["min"] < reserve["intact"]["min"] <= reserve["intact"]["median"]
    assert reserve["worst_single_failure"]["thruster"] in summary["episodes"][0]["probabilities"]
    # each thruster at its effectiveness over the log (main_port's loss in it): no more than intact, at every sample
    assert reserve["as_estimated"]["min"] <= reserve["intact"]["min"]
    assert reserve["as_estimated"]["median"] < reserve["intact"]["median"]
    text = verdict_text(summary)
    undecided = ", the worse case of its group," if ep["thruster"] is None else ""
    assert f"with main_port lost{undecided} the thrusters could still hold {ep['reserve_after']:.1f}x the load" in text
    assert f"at least {reserve['intact']['min']:.1f}x the load intact" in text


def test_a_failure_in_the_first_minutes_is_found_without_a_fault_free_start(outdir):
    """bow2 dies at 400 s, inside what the paper would take as its calibration span."""
    summary = _summary("bow2_early", "default", outdir)
    first = summary["episodes"][0]
    assert 400.0 <= first["detected_at_s"] <= 400.0 + 120.0 and first["group"] == "bow"
    assert first["onset_interval_s"][0] <= 400.0 <= first["onset_interval_s"][1] + 30.0
    assert summary["parameters"]["calibration"] == "whole"


def test_the_summary_records_the_whole_method():
    summary = _summary("fault_free", "default", __import__("tempfile").mkdtemp())
    assert method_from_parameters(json.loads(json.dumps(summary["parameters"]))) == METHODS["default"]


def test_an_unknown_choice_is_rejected_not_replaced():
    with pytest.raises(ValueError, match="threshold"):
        check_config(replace(METHODS["default"], threshold="envelop"))


def test_a_strong_wind_change_without_failure_does_not_alarm(outdir):
    summary = _summary("fault_free_wind_shift", "default", outdir)
    assert summary["episodes"] == [] and summary["status"] == "ok"


def test_paper_method_runs_and_keeps_to_its_equations(outdir, vessel):
    summary = _summary("bow1_total", "paper", outdir)
    th = summary["threshold"]
    assert th["k"] == 1.0 and th["delta"] == pytest.approx(th["mu"] + th["sigma"], rel=1e-6)
    assert summary["episodes"], "k = 1 flags windows"
    for ep in summary["episodes"]:
        assert sum(ep["probabilities"].values()) == pytest.approx(1.0, abs=1e-5)
        assert ep["effectiveness"] is None  # the paper estimates no effectiveness
        s = np.array([ep["score"][n] for n in vessel.names])
        # P_i = 1 - s_i / sum(s), divided by N - 1
        expected = (1 - s / s.sum()) / (len(s) - 1)
        np.testing.assert_allclose([ep["probabilities"][n] for n in vessel.names], expected, rtol=1e-4, atol=1e-6)


def test_bow1_detected_with_paper_isolation_after_the_onset(vessel):
    voyage, _ = load_voyage(sample_path("bow1_total"))
    truth = load_scenario(scenario_path("bow1_total"))[0].wind_curve(vessel.frontal_area_m2, vessel.lateral_area_m2)
    analysis = analyze_voyage(voyage, METHODS["paper"], wind_curve=truth)  # the paper's model with the true curves
    after = [e for e in analysis.episodes if e.detected_at_s >= 1500.0]
    assert after and after[0].detected_at_s < 1500.0 + 240.0
    assert after[0].group == "bow"  # the paper isolates the pair


@pytest.mark.parametrize("stem", ["fault_free", "bow_two_episodes"])
def test_summary_meets_the_contract(stem, tmp_path):
    result = runner.invoke(app, ["analyze", str(sample_path(stem)), "--out", str(tmp_path)])
    assert result.exit_code == (0 if stem == "fault_free" else 1), result.output
    path = tmp_path / f"{stem}.summary.json"
    doc = json.loads(path.read_text())
    assert summary_problems(doc) == []
    checker = SHARED / "tools" / "check_summary.py"
    if checker.is_file():  # the team's own checker, beside the clone: a second, independent reading
        check = subprocess.run([sys.executable, str(checker), str(path)], capture_output=True, text=True)
        assert check.returncode == 0, check.stdout + check.stderr
    assert doc["input"] == f"{stem}.mcap" and doc["vessel"] == "OSV-83" and doc["status"] == "ok"
    assert "no thruster failure" in result.output if stem == "fault_free" else "2 episode(s)" in result.output
    assert not list(tmp_path.glob("*.part"))


def test_bad_input_exits_2_with_one_line(tmp_path):
    bad = tmp_path / "broken.mcap"
    bad.write_bytes(b"\x89MCAP0\r\n" + b"\x00" * 100)
    result = runner.invoke(app, ["analyze", str(bad), "--out", str(tmp_path)])
    assert result.exit_code == 2
    assert "broken.mcap" in result.output and "Traceback" not in result.output
    assert not list(tmp_path.glob("*.summary.json"))
    out = tmp_path / "new" / "out"  # folders the failed run made are gone again; one that was there stays
    evidence = tmp_path / "evidence"
    result = runner.invoke(app, ["analyze", str(bad), "--out", str(out), "--evidence", str(evidence)])
    assert result.exit_code == 2 and not (tmp_path / "new").exists() and not evidence.exists()
    assert tmp_path.is_dir()


def test_every_command_has_help():
    for cmd in ([], ["analyze"], ["inspect"], ["fit-wind"], ["simulate"], ["make-samples"]):
        result = runner.invoke(app, [*cmd, "--help"])
        assert result.exit_code == 0 and "Usage" in result.output
    listed = runner.invoke(app, ["--help"]).output
    order = [listed.index(f"│ {c} ") for c in ("analyze", "batch", "inspect", "fit-wind", "simulate", "make-samples")]
    assert order == sorted(order)  # what a user runs first comes first; the simulator's commands last


def test_inspect_shows_style_topics_and_rates():
    result = runner.invoke(app, ["inspect", str(sample_path("vessel_style_main_port"))])
    assert result.exit_code == 0, result.output
    assert "style: vessel" in result.output and "/gnss/fix" in result.output and "2.00 Hz" in result.output


def test_a_second_failure_while_the_first_lasts_is_its_own_episode(tmp_path):
    from .conftest import make_log

    path = make_log(tmp_path / "seq.mcap", scenario={"duration_s": 3000.0, "seed": 31},
                    wind={"speed_mps": 15.0, "from_deg": 70.0},
                    failures=[{"thruster": "bow1", "onset_s": 1500.0}, {"thruster": "stern2", "onset_s": 2200.0}])
    voyage, _ = load_voyage(path)
    episodes = analyze_voyage(voyage, METHODS["default"]).episodes
    assert [e.group for e in episodes] == ["bow", "stern"]
    assert 1500.0 <= episodes[0].detected_at_s <= 1500.0 + DETECTION_DELAY_MAX_S
    assert 2200.0 <= episodes[1].detected_at_s <= 2200.0 + DETECTION_DELAY_MAX_S
    assert episodes[0].ended_at_s is None and episodes[1].ended_at_s is None  # neither recovers
    assert episodes[1].effectiveness == pytest.approx(0.0, abs=0.3)
    assert episodes[1].isolation.base is not None  # isolated with the bow failure in the model


def test_an_unusable_out_folder_is_refused_before_the_analysis(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    for out in (blocker, blocker / "below"):
        result = runner.invoke(app, ["analyze", str(sample_path("fault_free")), "--out", str(out)])
        assert result.exit_code == 2, result.output
        assert "internal error" not in result.output and str(blocker) in result.output


def test_without_a_vessel_file_the_summary_says_the_default_was_used(tmp_path):
    from dpfdi_batch.logio.writer import McapContent, write_mcap
    from dpfdi_batch.simulator import parse_scenario, resolve_vessel, simulate_run
    from dpfdi_batch.simulator.sensors import osc_series

    sc = parse_scenario({"scenario": {"name": "bare", "duration_s": 900.0, "seed": 5}}, "bare")
    v, _ = resolve_vessel(sc.vessel)
    log = tmp_path / "bare.mcap"
    write_mcap(log, McapContent(series=osc_series(sc, v, simulate_run(sc, v))))  # no vessel.toml attached
    result = runner.invoke(app, ["analyze", str(log), "--out", str(tmp_path), "--no-report", "--no-mcap"])
    assert result.exit_code in (0, 1), result.output
    doc = json.loads((tmp_path / "bare.summary.json").read_text())
    assert doc["status"] == "degraded" and any("OSV-83 was used" in w for w in doc["warnings"])
    assert "Input degraded" in result.output and summary_problems(doc) == []


def test_inspect_describes_a_log_its_vessel_file_does_not_fit():
    result = runner.invoke(app, ["inspect", str(sample_path("fault_free")), "--vessel",
                                 str(ROOT / "pipelines" / "vessels" / "psv5.toml")])
    assert result.exit_code == 0, result.output
    assert "/vessel/pose" in result.output and "cannot be analysed as it is" in result.output
    assert "length 6" in result.output and "5 thrusters" in result.output


@pytest.mark.parametrize("sample", SAMPLES, ids=lambda s: s.stem)
def test_a_model_never_validated_says_so_everywhere(sample, outdir):
    """Validation on the held-back part of the log, or a note of why there was none, in the summary, the terminal
    verdict and the report; never a silent `ok` with neither."""
    from dpfdi_batch.report.html import render
    from dpfdi_batch.report.summary import verdict_text

    summary = _summary(sample.stem, "default", outdir)  # the page drawn from it here: other tests write the same
    report = render(summary, verdict_text(summary), {}, "dpfdi-batch analyze", "0" * 64)  # folder with --method paper
    assert ("validation" in summary) != ("validation_note" in summary), summary.get("validation_note")
    said = "Model not validated" in verdict_text(summary)
    assert said == ("validation_note" in summary)
    assert ("Model not validated.</strong>" in report) == said
    assert ("Validation on the held-back part" in report) == (not said)
    if said:  # the held-back span it names is the last 40 % of the log, and that part lay in an episode or a gap
        note = summary["validation_note"]
        lo = summary["duration_s"] * summary["parameters"]["fit_fraction"]
        assert f"({lo:.0f} to " in note and "inside episodes" in note
        assert summary["episodes"] and any(e["ended_at_s"] is None or e["ended_at_s"] > lo
                                           for e in summary["episodes"]), note
