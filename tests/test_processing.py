"""Processing pipelines (nightly, incident, paper, a user's own): they load, they are checked, nightly is the
default method exactly, and the CLI takes a processing pipeline and a logger mapping together."""

import json
import shutil

import polars as pl
import pytest
from typer.testing import CliRunner

from dpfdi_batch.cli import app
from dpfdi_batch.errors import PipelineFileError
from dpfdi_batch.fdi.methods import DEFAULT, PAPER
from dpfdi_batch.processing import PROCESSING, load_processing, processing_path
from dpfdi_batch.report.contract import summary_problems
from dpfdi_batch.report.summary import verdict_text
from dpfdi_batch.runner import analyze_file

from .conftest import ROOT, sample_path

runner = CliRunner()


def test_every_shipped_processing_pipeline_loads_and_names_its_file():
    for name in PROCESSING:
        proc = load_processing(name)
        assert proc.name == name and len(proc.sha256) == 64 and proc.source == f"shipped {name}"
        assert proc.outputs.figures and proc.method.window_s > 0
    assert load_processing("nightly").method == DEFAULT  # the default method, every field
    assert load_processing("paper").method == PAPER
    incident = load_processing("incident")
    # detection as nightly, but an episode of one window is kept: an investigator wants a short dropout shown
    assert incident.method == DEFAULT.__class__(**{**DEFAULT.__dict__, "name": "incident", "min_duration_s": 60.0})
    assert "replay" in incident.outputs.figures and incident.outputs.replay_s == 600.0


def test_the_format_doc_lists_every_key_of_every_section():
    """docs/PIPELINES.md's table names each key a processing pipeline takes, so a key added to the method is
    documented where users look it up."""
    from dpfdi_batch.processing import OTHER, SECTIONS, WIND_FIT_KEYS

    rows = {line.split("|")[1].strip(): line for line in (ROOT / "docs" / "PIPELINES.md").read_text().splitlines()
            if line.startswith("| `[")}
    sections = {**SECTIONS, "wind_fit": WIND_FIT_KEYS, **{s: tuple(keys) for s, keys in OTHER.items()}}
    missing = [f"[{s}] {k}" for s, keys in sections.items() for k in keys
               if f"`{k}`" not in rows.get(f"`[{s}]`", "")]
    assert not missing, missing


def _copy_with(tmp_path, old: str, new: str):
    text = processing_path("nightly").read_text()
    assert old in text
    path = tmp_path / "mine.toml"
    path.write_text(text.replace(old, new))
    return path


@pytest.mark.parametrize("old, new, words", [
    ("envelope_margin = 1.5", "envelope_margn = 1.5", "unknown key detection.envelope_margn"),
    ("step_s = 10.0", "step_s = -10.0", "detection.step_s = -10.0 is out of range"),
    ('threshold = "envelope"', 'threshold = "envelop"', "threshold = 'envelop' is not one of"),
    ("bias_memory_s = 300.0", 'bias_memory_s = "long"', "bias_memory_s = 'long' should be a float"),
    ("[outputs]", "[output]", "unknown section [output]"),
    ("wave_drift_glr_ratios = []", "wave_drift_glr_ratios = [5.5]", "wave_drift_glr_ratios takes two ratios"),
    ('"modes"]', '"modes", "sankey"]', "unknown figure 'sankey'"),
])
def test_a_bad_key_in_a_copy_is_an_error_naming_file_and_key(tmp_path, old, new, words):
    path = _copy_with(tmp_path, old, new)
    with pytest.raises(PipelineFileError) as err:
        load_processing(str(path))
    assert str(path) in str(err.value) and words in str(err.value)


def test_the_nightly_pipeline_reproduces_the_default_results_exactly(tmp_path):
    a = analyze_file(sample_path("bow1_total"), tmp_path / "a", report=False, annotated=False).summary
    b = analyze_file(sample_path("bow1_total"), tmp_path / "b", report=False, annotated=False,
                     processing="nightly").summary
    c = analyze_file(sample_path("bow1_total"), tmp_path / "c", report=False, annotated=False,
                     processing=str(processing_path("nightly"))).summary
    for key in ("episodes", "threshold", "parameters", "thruster_health", "method"):
        assert a[key] == b[key] == c[key], key
    assert a["processing"]["name"] == "nightly" and c["processing"]["file"].endswith("nightly.toml")
    assert a["processing"]["sha256"] == c["processing"]["sha256"]


def test_a_users_pipeline_changes_the_run_and_is_recorded(tmp_path):
    path = _copy_with(tmp_path, "envelope_margin = 1.5", "envelope_margin = 3.0")
    base = analyze_file(sample_path("bow1_total"), tmp_path / "a", report=False, annotated=False).summary
    mine = analyze_file(sample_path("bow1_total"), tmp_path / "b", report=False, annotated=False,
                        processing=str(path)).summary
    assert mine["parameters"]["envelope_margin"] == 3.0
    assert mine["threshold"]["delta"] > 1.6 * base["threshold"]["delta"]  # margin x 2, the 0.5 m floor kept
    assert mine["processing"]["file"] == str(path) and mine["configuration_sha256"] != base["configuration_sha256"]


def test_an_episode_shorter_than_the_least_length_is_listed_as_a_transient(tmp_path):
    """bow_two_episodes: bow1 down 1500-1900 s and again from 2300 s. With a least episode length of 420 s the
    first is no episode but is listed, with its group, in the summary and the report; the second stays."""
    path = _copy_with(tmp_path, "min_duration_s = 240.0", "min_duration_s = 420.0")
    run = analyze_file(sample_path("bow_two_episodes"), tmp_path / "out", processing=str(path), annotated=False)
    doc = run.summary
    assert [e["group"] for e in doc["episodes"]] == ["bow"] and 2300 <= doc["episodes"][0]["detected_at_s"] <= 2400
    assert len(doc["transients"]) == 1, doc["transients"]
    short = doc["transients"][0]
    assert short["group"] == "bow" and 1500 <= short["detected_at_s"] <= 1560
    assert 1850 <= short["ended_at_s"] <= short["detected_at_s"] + 420 and short["explained"] >= 0.6
    assert summary_problems(doc) == []
    assert "1 shorter alarm(s), over within 420 s: bow group (thruster undecided) at 15" in verdict_text(doc)
    html = (tmp_path / "out" / "bow_two_episodes.report.html").read_text()
    assert "Shorter alarms, not reported as episodes" in html and f"{short['detected_at_s']:.1f} s" in html
    nightly = analyze_file(sample_path("bow_two_episodes"), tmp_path / "n", report=False, annotated=False).summary
    assert [e["group"] for e in nightly["episodes"]] == ["bow", "bow"] and nightly["transients"] == []
    logs = tmp_path / "logs"  # a fleet night with that pipeline: the fleet table says it too
    logs.mkdir()
    shutil.copy(sample_path("bow_two_episodes"), logs / "night.mcap")
    result = CliRunner().invoke(app, ["batch", str(logs), "--out", str(tmp_path / "fleet"), "--pipeline", str(path),
                                      "--no-report"])
    assert result.exit_code == 1, result.output
    row = pl.read_csv(tmp_path / "fleet" / "fleet.csv").row(0, named=True)
    assert row["episodes"] == 1
    assert row["shorter_alarms"] == f"bow {short['detected_at_s']:.0f}-{short['ended_at_s']:.0f} s"


def test_cli_takes_a_processing_pipeline_with_the_style_recognised_or_a_mapping(tmp_path):
    out = tmp_path / "out"
    res = runner.invoke(app, ["analyze", str(sample_path("vessel_style_main_port")), "--pipeline", "incident",
                              "--out", str(out), "--no-report", "--no-mcap"])
    assert res.exit_code == 1, res.output
    doc = json.loads((out / "vessel_style_main_port.summary.json").read_text())
    assert doc["pipeline"] == "vessel" and doc["processing"]["name"] == "incident" and doc["method"] == "incident"
    assert doc["episodes"] and doc["episodes"][0]["group"] == "main"
    # a logger mapping given to --pipeline (as before) maps the topics, the processing stays nightly
    res = runner.invoke(app, ["analyze", str(sample_path("vessel_style_main_port")), "--pipeline", "vessel",
                              "--logger", str(ROOT / "pipelines" / "vessel.toml"), "--out", str(out)])
    assert res.exit_code == 2 and "give one" in res.output
    res = runner.invoke(app, ["analyze", str(sample_path("vessel_style_main_port")), "--pipeline", "incident",
                              "--logger", "vessel", "--out", str(out), "--no-report", "--no-mcap"])
    assert res.exit_code == 1, res.output
    res = runner.invoke(app, ["analyze", str(sample_path("fault_free")), "--pipeline", "incident", "--method",
                              "paper", "--out", str(out)])
    assert res.exit_code == 2 and "give one" in res.output


def test_batch_runs_a_processing_pipeline_and_inspect_says_it_is_not_a_mapping(tmp_path):
    logs = tmp_path / "logs"
    logs.mkdir()
    (logs / "a.mcap").write_bytes(sample_path("bow1_total").read_bytes())
    res = runner.invoke(app, ["batch", str(logs), "--pipeline", "paper", "--out", str(tmp_path / "out"),
                              "--no-report"])
    assert res.exit_code in (0, 1), res.output
    assert json.loads((tmp_path / "out" / "a.summary.json").read_text())["method"] == "paper"
    res = runner.invoke(app, ["inspect", str(sample_path("bow1_total")), "--pipeline", "incident"])
    assert res.exit_code == 2 and "a processing pipeline, not a logger mapping" in res.output


def test_analyze_reports_its_stages_in_order(tmp_path):
    stages = []
    analyze_file(sample_path("fault_free"), tmp_path, progress=stages.append)
    assert stages == ["reading the log", "calibrating, detecting, isolating", "drawing the report",
                      "writing the annotated MCAP", "writing the summary"]
    res = runner.invoke(app, ["analyze", str(sample_path("fault_free")), "--out", str(tmp_path / "b"), "--no-report",
                              "--no-mcap"])
    assert res.exit_code == 0 and "%" not in res.output  # no bar where stderr is not a terminal


def test_an_undecided_episode_states_its_groups_probability_as_such():
    """Where isolation names no thruster, the p in the verdict is the group's (the pair's sum), said so."""
    episode = {"thruster": None, "group": "main", "probabilities": {"main_port": 0.5, "main_stbd": 0.4, "bow": 0.1},
               "group_probability": 0.9, "detected_at_s": 10.0, "ended_at_s": None, "effectiveness": 0.0}
    doc = {"input": "x.mcap", "vessel": "V", "duration_s": 100.0, "method": "default", "episodes": [episode],
           "status": "ok", "warnings": []}
    assert ("main group (thruster undecided) from 10.0 s to the end of the log (the group's p = 0.90, delivering "
            "about 0% of command)") in verdict_text(doc)
    named = {**episode, "thruster": "main_port"}
    assert "main_port from 10.0 s to the end of the log (p = 0.50," in verdict_text({**doc, "episodes": [named]})


def test_a_misspelt_pipeline_name_is_told_the_names_there_are(tmp_path):
    from typer.testing import CliRunner

    from dpfdi_batch.cli import app

    from .conftest import sample_path

    res = CliRunner().invoke(app, ["analyze", str(sample_path("fault_free")), "--pipeline", "nightlly", "--out",
                                   str(tmp_path / "out")])
    assert res.exit_code == 2 and "Traceback" not in res.output
    assert "did you mean nightly?" in res.output and "incident" in res.output and "osc" in res.output


def test_a_copy_may_turn_on_the_wave_drift_learnt_from_the_log(tmp_path):
    path = _copy_with(tmp_path, "wave_drift = false", "wave_drift = true")
    text = path.read_text().replace("wave_drift_axes = [true, true, true]", "wave_drift_axes = [true, false, false]")
    path.write_text(text)
    method = load_processing(str(path)).method
    assert method.wave_drift and method.wave_drift_axes == (True, False, False)
    assert method == DEFAULT.__class__(**{**DEFAULT.__dict__, "wave_drift": True,
                                          "wave_drift_axes": (True, False, False)})
