"""Post-incident investigation: a time window, the onset before the alarm, the counterfactual replay, what else
could explain it, and the evidence bundle, on the two-episode sample log through the real CLI."""

import csv
import datetime as dt
import json

import numpy as np
import pyarrow.parquet as pq
import pytest
from typer.testing import CliRunner

from dpfdi_batch.cli import app
from dpfdi_batch.fdi.detection import SEQUENTIAL_LOOKAHEAD_S

from .conftest import sample_path, scenario_truth

runner = CliRunner()
FROM_S, TO_S = 2100.0, 3000.0  # around the second episode of bow_two_episodes (bow2 dead from 2300 s)


@pytest.fixture(scope="module")
def incident(tmp_path_factory):
    root = tmp_path_factory.mktemp("incident")
    out, bundle = root / "out", root / "evidence"
    res = runner.invoke(app, ["analyze", str(sample_path("bow_two_episodes")), "--pipeline", "incident",
                              "--from", f"{FROM_S:g}", "--to", f"{TO_S:g}", "--evidence", str(bundle),
                              "--out", str(out), "--no-mcap"])
    assert res.exit_code == 1, res.output
    return out, bundle, json.loads((out / "bow_two_episodes.summary.json").read_text())


def test_the_window_finds_only_its_episode_with_its_onset(incident):
    _out, _bundle, summary = incident
    truth = [f for f in scenario_truth("bow_two_episodes")["failures"] if FROM_S <= f["onset_s"] <= TO_S]
    assert len(truth) == 1 and len(summary["episodes"]) == 1, summary["episodes"]
    ep, onset = summary["episodes"][0], truth[0]["onset_s"]
    assert ep["group"] == "bow"
    assert abs(ep["onset_s"] - onset) <= 40.0, ep
    lo, hi = ep["onset_interval_s"]
    assert lo <= onset <= hi and hi <= ep["detected_at_s"] + 1e-6
    assert summary["window"]["from_s"] == FROM_S and summary["processing"]["name"] == "incident"
    assert ep["caveats"] and "cannot tell them apart" in ep["caveats"][0]  # the close bow pair, said plainly


def test_a_utc_window_is_the_same_window(incident, tmp_path):
    _out, _bundle, summary = incident
    utc = dt.datetime.fromtimestamp(summary["start_ns"] / 1e9 + FROM_S, tz=dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
    res = runner.invoke(app, ["analyze", str(sample_path("bow_two_episodes")), "--pipeline", "incident", "--from",
                              utc, "--to", f"{TO_S:g}", "--out", str(tmp_path), "--no-report", "--no-mcap"])
    assert res.exit_code == 1, res.output
    doc = json.loads((tmp_path / "bow_two_episodes.summary.json").read_text())
    assert doc["window"]["from_s"] == pytest.approx(FROM_S, abs=1.0)
    assert [e["detected_at_s"] for e in doc["episodes"]] == [e["detected_at_s"] for e in summary["episodes"]]
    res = runner.invoke(app, ["analyze", str(sample_path("bow_two_episodes")), "--from", "5000", "--out",
                              str(tmp_path)])
    assert res.exit_code == 2 and "after the log ends" in res.output


def test_the_judged_window_is_echoed_in_utc_too(incident):
    out, _bundle, summary = incident
    start = dt.datetime.fromtimestamp(summary["start_ns"] / 1e9, tz=dt.UTC)
    win = summary["window"]  # its end: the log's last sample at or before --to
    utc = [(start + dt.timedelta(seconds=t)).strftime("%Y-%m-%d %H:%M:%S UTC") for t in (win["from_s"], win["to_s"])]
    page = (out / "bow_two_episodes.report.html").read_text()
    assert f"judged only from {FROM_S:.0f} s ({utc[0]}) to {TO_S:.0f} s ({utc[1]})" in page
    from dpfdi_batch.report.summary import verdict_text

    assert f"judged from {FROM_S:.0f} s to {TO_S:.0f} s, {utc[0]} to {utc[1]}" in verdict_text(summary)


def test_the_replay_figure_is_in_the_report(incident):
    out, _bundle, _summary = incident
    png = out / "bow_two_episodes.replay1.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    page = (out / "bow_two_episodes.report.html").read_text()
    assert "id='fig-replay1'" in page and "What else could explain episode 1" in page


def test_the_evidence_bundle_opens_in_other_tools_and_documents_every_column(incident):
    out, bundle, summary = incident
    readme = (bundle / "README.md").read_text()
    for name in ("frame", "windows", "limit", "replay", "sequential"):
        table = pq.read_table(bundle / f"{name}.parquet")  # pyarrow, not the polars that wrote it
        with open(bundle / f"{name}.csv", newline="") as fh:
            rows = list(csv.reader(fh))
        assert rows[0] == table.column_names and len(rows) - 1 == table.num_rows > 0, name
        for col in table.column_names:
            stem = col.split("_")[0] if col.startswith(("thrust_", "angle_")) else col
            assert stem in readme, (name, col)
    frame = pq.read_table(bundle / "frame.parquet").to_pydict()
    assert min(frame["t_s"]) >= FROM_S and max(frame["t_s"]) <= TO_S
    seq = pq.read_table(bundle / "sequential.parquet").to_pydict()  # the test crossed its limit at the detection,
    first = next(e for e in summary["episodes"] if e["detected_at_s"] >= FROM_S)  # dated when its data was in
    at = int(np.argmin(np.abs(np.asarray(seq["t_s"]) - (first["detected_at_s"] - SEQUENTIAL_LOOKAHEAD_S))))
    assert abs(seq["t_s"][at] - (first["detected_at_s"] - SEQUENTIAL_LOOKAHEAD_S)) < 0.01
    assert first["alarm"] == "sequential test" and seq["ratio"][at] > 1.0 >= seq["ratio"][at - 1]
    assert seq["thruster"][at] in ("bow1", "bow2") and seq["onset_s"][at] <= first["detected_at_s"]
    replay = pq.read_table(bundle / "replay.parquet").to_pydict()
    modes = set(replay["mode"])
    assert "healthy vessel" in modes and len(modes) >= 2
    assert (bundle / "summary.json").read_bytes() == (out / "bow_two_episodes.summary.json").read_bytes()
    assert json.loads((bundle / "windfit.json").read_text())["vessel"] == summary["vessel"]
    # the healthy vessel's replay is further from what happened than the isolated failure's
    by_mode = {}
    for m, r in zip(replay["mode"], replay["residual_m"], strict=True):
        by_mode.setdefault(m, []).append(r)
    mean = {m: sum(v) / len(v) for m, v in by_mode.items()}
    healthy = mean.pop("healthy vessel")
    assert min(mean.values()) < 0.5 * healthy, mean


def test_bad_window_and_evidence_options_are_one_line_errors(tmp_path):
    log = str(sample_path("fault_free"))
    (tmp_path / "a_file").write_text("")
    for extra, words in ((["--from", "abc"], "neither seconds from the log start nor a UTC time"),
                         (["--from", "100", "--to", "50"], "--from (100.0 s) is not before --to (50.0 s)"),
                         (["--from", "5000"], "the window starts (5000.0 s) after the log ends; the log runs 0 to "),
                         (["--to", "2025-12-06T05:40:00Z"], "before the log starts"),
                         (["--evidence", str(tmp_path / "a_file")], "--evidence is not a folder")):
        res = runner.invoke(app, ["analyze", log, "--out", str(tmp_path / "out"), *extra])
        assert res.exit_code == 2 and words in res.output, (extra, res.output)
    assert not (tmp_path / "out" / "fault_free.summary.json").exists()
