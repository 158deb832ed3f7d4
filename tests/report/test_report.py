"""Outputs: the annotated MCAP (checked by the mcap library and by Foxglove's TypeScript reader), the PNG
figures and the self-contained HTML report (escaped, rendered in headless Chromium)."""

import datetime as dt
import json

import pytest
from mcap.reader import make_reader

from dpfdi_batch.runner import analyze_file

from ..browser.chromium import chromium, layout, run
from ..conftest import ROOT, node_read, sample_path

NEW_TOPICS = {"/dpfdi/residual", "/dpfdi/prediction", "/dpfdi/window", "/dpfdi/mode_residual", "/dpfdi/episodes"}


@pytest.fixture(scope="module")
def two(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    result = analyze_file(sample_path("bow_two_episodes"), out, command="dpfdi-batch analyze bow_two_episodes.mcap")
    return out, result.summary


def _messages(path):
    with open(path, "rb") as fh:
        reader = make_reader(fh, validate_crcs=True)
        return [(ch.topic, schema.name, m.log_time, m.publish_time, m.sequence, bytes(m.data))
                for schema, ch, m in reader.iter_messages()]


def test_annotated_mcap_keeps_every_original_message(two):
    out, _summary = two
    original = _messages(sample_path("bow_two_episodes"))
    annotated = _messages(out / "bow_two_episodes.annotated.mcap")
    kept = [m for m in annotated if m[0] not in NEW_TOPICS]
    assert sorted(kept) == sorted(original)
    counts = {t: sum(1 for m in annotated if m[0] == t) for t in NEW_TOPICS}
    assert all(n > 0 for n in counts.values()), counts
    logs = [json.loads(m[5]) for m in annotated if m[0] == "/dpfdi/episodes"]
    assert [x["level"] for x in logs] == [4, 2, 4]  # detection, recovery, detection
    assert logs[0]["message"].startswith("episode 1: bow")


def test_annotated_mcap_summary_metadata_and_attachments(two):
    out, summary = two
    with open(out / "bow_two_episodes.annotated.mcap", "rb") as fh:
        reader = make_reader(fh)
        s = reader.get_summary()
        assert s.chunk_indexes and {c.compression for c in s.chunk_indexes} == {"zstd"}
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        atts = {a.name: a for a in reader.iter_attachments()}
    assert {"dpfdi.scenario", "dpfdi.analysis", "dpfdi.wind_fit"} <= set(meta)
    assert meta["dpfdi.analysis"]["method"] == "default" and len(meta["dpfdi.analysis"]["input_sha256"]) == 64
    assert json.loads(meta["dpfdi.wind_fit"]["fit"])["order"] == 5
    assert json.loads(atts["bow_two_episodes.summary.json"].data)["episodes"] == summary["episodes"]
    beside = (out / "bow_two_episodes.summary.json").read_bytes()
    assert atts["bow_two_episodes.summary.json"].data == beside  # the embedded summary is the final one
    assert atts["bow_two_episodes.report.html"].data.startswith(b"<!DOCTYPE html>")
    assert "vessel.toml" in atts


def test_foxglove_typescript_reader_opens_the_annotated_mcap(two, node_reader):
    out, _summary = two
    path = out / "bow_two_episodes.annotated.mcap"
    run = node_read(node_reader, path)
    assert run.returncode == 0, run.stderr
    doc = json.loads(run.stdout)
    with open(path, "rb") as fh:
        py_counts = make_reader(fh).get_summary().statistics.channel_message_counts
    with open(path, "rb") as fh:
        chans = make_reader(fh).get_summary().channels
    expected = {chans[c].topic: n for c, n in py_counts.items()}
    assert {t: v["count"] for t, v in doc["topics"].items()} == expected
    assert doc["topics"]["/dpfdi/episodes"]["schema"] == "foxglove.Log"
    assert doc["firstEpisodeLog"]["level"] == 4
    assert doc["attachments"]["bow_two_episodes.report.html"]["mediaType"] == "text/html"
    assert "dpfdi.analysis" in doc["metadata"]
    assert doc["compression"] == ["zstd"] and doc["messageCount"] == sum(expected.values())


def test_foxglove_typescript_reader_rejects_a_truncated_file(tmp_path, node_reader):
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(sample_path("fault_free").read_bytes()[:5000])
    run = node_read(node_reader, cut)
    assert run.returncode == 1 and "cut.mcap" in run.stderr


def test_every_figure_is_a_png_and_embedded_in_the_report(two):
    out, summary = two
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert {"bow_two_episodes.residual.png", "bow_two_episodes.zooms.png", "bow_two_episodes.probabilities.png",
            "bow_two_episodes.modes1.png",
            "bow_two_episodes.modes2.png", "bow_two_episodes.windfit.png", "bow_two_episodes.track.png",
            "bow_two_episodes.thrust.png", "bow_two_episodes.validation.png",
            "bow_two_episodes.health.png", "bow_two_episodes.capability.png"} <= set(pngs)
    for p in out.glob("*.png"):
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    page = (out / "bow_two_episodes.report.html").read_text()
    assert page.count("<img ") == len(pngs) and page.count("data:image/png;base64,") == len(pngs)
    assert "http://" not in page and "https://" not in page  # nothing to fetch: opens from a USB stick
    assert summary["outputs"] == ["bow_two_episodes.windfit.json", *(f"bow_two_episodes.{k}.png" for k in
                                    ("residual", "zooms", "track", "thrust", "health", "capability", "windfit",
                                     "validation", "probabilities",
                                     "modes1", "modes2")),
                                  "bow_two_episodes.report.html", "bow_two_episodes.annotated.mcap"]


def test_the_report_says_what_was_left_after_each_loss(two):
    out, summary = two
    page = (out / "bow_two_episodes.report.html").read_text()
    assert "<h2>Station-keeping reserve</h2>" in page and "id='fig-capability'" in page
    for k, e in enumerate(summary["episodes"], 1):
        assert e["thruster"] is None  # the bow pair: only the group named, and the reserve row says so
        said = f"{e['group']} group (as {e['reserve_after_lost']}, the worse case)"
        assert f"episode {k}: just before the onset, intact / with {said} as estimated" in page
        assert f"{e['reserve_before']:.2f}x / {e['reserve_after']:.2f}x" in page


def test_a_capability_case_names_the_group_where_isolation_named_no_thruster():
    from dpfdi_batch.fdi.reserve import episode_case_label

    assert episode_case_label(1, None, "bow", "bow1", 0.0) == "episode 1: bow group at 0% (as bow1, the worse case)"
    assert episode_case_label(2, "azi_port", "azi_port", "azi_port", 0.06) == "episode 2: azi_port at 6%"


def test_the_health_table_says_the_loss_each_thruster_could_hide_in_words(two):
    """Detection's blind share per thruster as a loss of its command, and a thruster whose total loss would pass
    unseen (a main propeller under beam wind) said so, not as "not even a total loss"."""
    out, summary = two
    page = (out / "bow_two_episodes.report.html").read_text()
    for name, h in summary["thruster_health"].items():
        d = h["detectable_loss"]
        said = "none: even its total loss would pass unseen" if d >= 1.0 else f"a loss of {d:.0%} of its command"
        assert f"<td>{name}</td><td>{h['effectiveness']:.0%}</td>" in page and f"<td>{said}</td></tr>" in page
    assert any(h["detectable_loss"] >= 1.0 for h in summary["thruster_health"].values())
    assert "a thruster delivers 100 % of its command outside episodes" in page


def test_an_episode_s_onset_and_end_are_given_in_utc_as_its_detection_is(two):
    out, summary = two
    page = (out / "bow_two_episodes.report.html").read_text()
    start = dt.datetime.fromtimestamp(summary["start_ns"] / 1e9, tz=dt.UTC)
    first = summary["episodes"][0]
    for t_s in (first["onset_s"], first["ended_at_s"]):
        utc = (start + dt.timedelta(seconds=t_s)).strftime("%Y-%m-%d %H:%M:%S UTC")
        assert f"s<br><small>{utc}</small>" in page, (t_s, utc)


def test_the_run_table_tells_the_logger_mapping_from_the_processing_pipeline(two):
    out, summary = two
    page = (out / "bow_two_episodes.report.html").read_text()
    assert f"<tr><th>logger mapping</th><td>{summary['pipeline']};" in page
    proc = summary["processing"]
    assert f"<tr><th>processing pipeline</th><td>{proc['name']} (" in page and proc["sha256"] in page
    assert "<th>pipeline</th>" not in page


def test_text_from_the_log_is_escaped(tmp_path):
    evil = "<script>alert(1)</script>"
    text = (ROOT / "pipelines" / "vessels" / "osv83.toml").read_text().replace('name = "OSV-83"', f'name = "{evil}"')
    vessel = tmp_path / "evil.toml"
    vessel.write_text(text)
    analyze_file(sample_path("bow1_total"), tmp_path, vessel_path=vessel, annotated=False)
    page = (tmp_path / "bow1_total.report.html").read_text()
    assert "<script" not in page.lower()
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in page
    assert json.loads((tmp_path / "bow1_total.summary.json").read_text())["vessel"] == evil


def test_report_renders_in_headless_chromium(two, tmp_path):
    """As a reader sees it at 1200 px: every figure loaded and inside the window, nothing wider than it, no two
    blocks on top of each other, the verdict's words those of the summary; a screenshot that is not blank."""
    browser = chromium()
    out, summary = two
    page = out / "bow_two_episodes.report.html"
    seen = layout(browser, page, tmp_path)
    assert len(seen["images"]) == len(list(out.glob("*.png")))
    assert all(i["complete"] and i["natural"] > 0 and i["shown"] <= seen["width"] for i in seen["images"])
    assert seen["scroll_width"] <= seen["width"] and not seen["overlaps"]
    assert "2 episode(s)" in seen["text"]
    for e in summary["episodes"]:
        assert e["thruster"] is None and f"{e['group']} group (thruster undecided) from {e['detected_at_s']:.1f} s" \
            in seen["text"]
    shot = tmp_path / "shot.png"
    run(browser, tmp_path / "profile", f"--screenshot={shot}", "--window-size=1200,3000", page.resolve().as_uri())
    import matplotlib.image as mpimg

    img = mpimg.imread(shot)
    assert img.shape[0] >= 2000 and img[..., :3].std() > 0.1  # a rendered page, not a blank one


def test_the_layout_probe_sees_overlaps_and_overflow(tmp_path):
    """The browser checks above can fail: a page with a block over another and a table too wide for the window."""
    browser = chromium()
    page = tmp_path / "bad.html"
    page.write_text("<!doctype html><body><h2>one</h2><p style='margin-top:-30px'>over the heading</p>"
                    "<table style='width:3000px'><tr><td>wide</td></tr></table></body>")
    seen = layout(browser, page, tmp_path)
    assert seen["scroll_width"] > seen["width"]
    assert [(a["tag"], b["tag"]) for a, b in seen["overlaps"]] == [("H2", "P")]


def test_an_error_while_writing_leaves_nothing_of_the_set(tmp_path, monkeypatch):
    import dpfdi_batch.report.annotated as annotated

    def broken(*args, **kwargs):
        raise RuntimeError("disk gone")

    monkeypatch.setattr(annotated, "write_annotated", broken)
    with pytest.raises(RuntimeError, match="disk gone"):
        analyze_file(sample_path("bow1_total"), tmp_path, wind_store=tmp_path / "store")
    assert list(tmp_path.iterdir()) == []  # no figure, report, wind fit, staging folder or store entry


def test_the_report_names_the_wind_fits_form_as_fitted(two):
    out, summary = two
    page = (out / "bow_two_episodes.report.html").read_text()
    assert summary["wind_fit"]["form"] == "blendermann"
    assert "Wind fit: Blendermann&#x27;s form (5 parameters" in page  # escaped like all text of the page
    assert "Wind fit: Fourier order" not in page


def test_the_outputs_are_what_they_were(two, tmp_path):
    """Issue 40's check: every output but the figures and the page (tests/golden.py says why) is the same as the
    fingerprint committed in tests/golden_outputs/, so a change of structure that changes a result is seen. After
    a change meant to alter results: `python -m tests.golden`, and say in the commit why they changed."""
    from ..golden import GOLDEN, differences, fingerprint, golden

    out, _summary = two
    assert not differences(fingerprint(out, "bow_two_episodes"), golden("bow_two_episodes"))[:20]
    stem = "vessel_style_main_port"
    analyze_file(sample_path(stem), tmp_path, command=f"dpfdi-batch analyze {stem}.mcap", **GOLDEN[stem])
    assert not differences(fingerprint(tmp_path, stem), golden(stem))[:20]


def test_a_copy_that_cannot_be_made_leaves_the_rest_of_the_set_saying_so(tmp_path, monkeypatch):
    """The annotated copy fails after the page was staged: the summary and the page are staged again without it,
    and the set has every other file."""
    import dpfdi_batch.report.annotated as annotated
    from dpfdi_batch.errors import LogReadError

    def refuse(log, *_args):
        raise LogReadError(f"{log}: chunk 3 cannot be read again")

    monkeypatch.setattr(annotated, "write_annotated", refuse)
    stem = "vessel_style_main_port"
    summary = analyze_file(sample_path(stem), tmp_path).summary
    assert summary["status"] == "degraded"
    assert any(w.startswith("annotated MCAP not written:") and "chunk 3" in w for w in summary["warnings"])
    assert f"{stem}.annotated.mcap" not in summary["outputs"] and f"{stem}.report.html" in summary["outputs"]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([*summary["outputs"], f"{stem}.summary.json"])
    assert "annotated MCAP not written" in (tmp_path / f"{stem}.report.html").read_text()
