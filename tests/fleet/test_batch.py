"""The nightly batch: every log analysed on its own, bad ones reported without stopping the rest, one index."""

import json
import os
import re
import shutil

import pytest
from typer.testing import CliRunner

from dpfdi_batch.cli import app
from dpfdi_batch.fleet.batch import BatchItem, default_workers, exit_status, find_logs

from ..conftest import sample_path


def test_a_batch_survives_bad_logs_and_indexes_every_one(tmp_path):
    logs = tmp_path / "fleet"
    (logs / "osv" / "day1").mkdir(parents=True)
    (logs / "osv" / "day2").mkdir(parents=True)
    shutil.copy(sample_path("bow1_total"), logs / "osv" / "day1" / "voyage.mcap")
    shutil.copy(sample_path("fault_free"), logs / "osv" / "day2" / "voyage.mcap")  # same name, other folder
    shutil.copy(sample_path("fault_free"), logs / "osv" / "day2" / "a&<b>.mcap")  # a name that needs escaping
    (logs / "osv" / "day2" / "broken.mcap").write_bytes(b"\x89MCAP0\r\n" + b"\x00" * 100)
    before = {p: p.read_bytes() for p in logs.rglob("*.mcap")}
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["batch", str(logs), "--out", str(out), "--no-report", "--jobs", "2"])
    assert result.exit_code == 1, result.output  # a failure was found (bad logs do not hide it)
    assert {p: p.read_bytes() for p in logs.rglob("*.mcap")} == before  # inputs never modified

    index = json.loads((out / "batch.json").read_text())
    assert index["format"] == "dpfdi.batch/1" and index["logs"] == 4
    by_name = {(it["log"].split("/")[-2], it["log"].split("/")[-1]): it for it in index["items"]}
    failed = by_name[("day1", "voyage.mcap")]
    assert failed["status"] == "ok" and [e["group"] for e in failed["episodes"]] == ["bow"]
    assert 1500.0 < failed["episodes"][0]["detected_at_s"] < 1650.0
    summary = json.loads((out / failed["summary"]).read_text())
    assert summary["input"] == "voyage.mcap" and summary["episodes"] == failed["episodes"]
    assert by_name[("day2", "voyage.mcap")]["episodes"] == []
    assert (out / "day1" / "voyage.summary.json").is_file() and (out / "day2" / "voyage.summary.json").is_file()
    broken = by_name[("day2", "broken.mcap")]
    assert broken["status"] == "error" and "broken.mcap" in broken["error"] and broken["summary"] is None
    assert not list(out.rglob("broken.*"))  # nothing half-written for the bad log

    assert sum(line.startswith("[") for line in result.output.splitlines()) == 4  # not a terminal: a line a log
    broken_line = next(line for line in result.output.splitlines() if line.startswith("[") and "broken" in line)
    assert broken_line.count("broken.mcap") == 1  # the error names its log: the line does not name it again
    run_log = (out / "batch.log").read_text().splitlines()
    assert "start: 4 logs" in run_log[0] and "done: exit status 1" in run_log[-1] and len(run_log) == 6
    page = (out / "batch.html").read_text()
    assert "a&amp;&lt;b&gt;.mcap" in page and "<b>" not in page
    assert "4 logs: 1 with a thruster failure, 1 could not be analysed" in page
    logs_part = page.split("Logs, worst first")[1]
    order = [logs_part.index(x) for x in ("day1/voyage.mcap", "broken.mcap", "day2/voyage.mcap")]
    assert order == sorted(order)  # the failure, then the log that could not be read, then the clean ones
    assert "<th>episodes</th><th>input</th>" in logs_part and "<th>status</th>" not in logs_part
    assert "could not be analysed" in logs_part and ">ok<" not in logs_part  # the input's quality, in words
    trouble = page.split("Thrusters in trouble")[1].split("Logs, worst first")[0]
    assert "<td>OSV-83</td><td>bow group</td><td>1</td><td>1</td>" in trouble
    assert "(<a href='day1/voyage.summary.json'>summary</a>)" in page


def test_exit_status_puts_a_found_failure_first():
    ok = BatchItem("a", "ok", "a.json", None, "V", 1.0, [], [], None, 0.1)
    bad = BatchItem("b", "error", None, None, None, None, [], [], "b: broken", 0.1)
    fail = BatchItem("c", "ok", "c.json", None, "V", 1.0, [{"thruster": "bow1"}], [], None, 0.1)
    assert exit_status([ok]) == 0 and exit_status([ok, bad]) == 2 and exit_status([bad, fail]) == 1


def test_find_logs_skips_annotated_copies(tmp_path):
    (tmp_path / "x.mcap").write_bytes(b"")
    (tmp_path / "x.annotated.mcap").write_bytes(b"")
    assert find_logs([tmp_path]) == ([tmp_path / "x.mcap"], [])


def test_fifos_and_looping_links_are_passed_over_and_the_good_log_is_analysed(tmp_path):
    logs = tmp_path / "logs"
    logs.mkdir()
    shutil.copy(sample_path("fault_free"), logs / "good.mcap")
    os.mkfifo(logs / "pipe.mcap")  # opening it would block for ever
    (logs / "loop.mcap").symlink_to(logs / "loop.mcap")
    (logs / "dangling.mcap").symlink_to(logs / "nowhere.mcap")
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["batch", str(logs), str(tmp_path / "missing.mcap"), "--out", str(out),
                                      "--no-report"])
    assert result.exit_code == 2, result.output  # no failure; some inputs could not be analysed
    index = json.loads((out / "batch.json").read_text())
    by_name = {it["log"].rsplit("/", 1)[-1]: it for it in index["items"]}
    assert by_name["good.mcap"]["status"] == "ok"
    assert "FIFO" in by_name["pipe.mcap"]["error"] and "symlink" in by_name["loop.mcap"]["error"]
    assert "symlink" in by_name["dangling.mcap"]["error"] and by_name["missing.mcap"]["status"] == "error"
    assert "warning:" in result.output and "pipe.mcap" in result.output


def by_item(index: dict, name: str) -> str:
    """The input status batch.json gives the log of that file name."""
    return next(it["status"] for it in index["items"] if it["log"].endswith(name))


def test_a_second_run_skips_what_is_up_to_date_and_force_redoes_it(tmp_path):
    import polars as pl

    from dpfdi_batch.fleet.batch import FLEET_COLUMNS

    logs, out = tmp_path / "fleet", tmp_path / "out"
    logs.mkdir()
    shutil.copy(sample_path("bow1_total"), logs / "a.mcap")
    shutil.copy(sample_path("fault_free"), logs / "b.mcap")

    def run(*extra):
        result = CliRunner().invoke(app, ["batch", str(logs), "--out", str(out), "--no-report", *extra])
        assert result.exit_code == 1, result.output
        return result.output, json.loads((out / "batch.json").read_text())

    text, first = run()
    assert first["skipped_up_to_date"] == 0
    # each log's line: the verdict, then the input's quality, never a bare "ok" beside a failure
    assert re.search(r"a\.mcap: bow group from \d+ s to the end \(input (ok|degraded), ", text), text
    assert re.search(r"b\.mcap: no failure \(input (ok|degraded), ", text), text
    assert re.search(r"a\.mcap: 1 episode\(s\) \(input (ok|degraded)", text), text  # the closing list, too
    assert not re.search(r"^\s*(ok|degraded)\s", text, re.M), text
    text, second = run()
    assert "2 of 2 logs up to date" in text and second["skipped_up_to_date"] == 2
    assert [it["episodes"] for it in second["items"]] == [it["episodes"] for it in first["items"]]
    table = pl.read_csv(out / "fleet.csv")
    assert table.columns == list(FLEET_COLUMNS) and table.height == 2
    by_log = {row["log"].rsplit("/", 1)[-1]: row for row in table.iter_rows(named=True)}
    assert (by_log["a.mcap"]["input"], by_log["a.mcap"]["verdict"]) == (by_item(first, "a.mcap"), "failure found")
    assert by_log["b.mcap"]["verdict"] == "no failure" and "status" not in table.columns  # no bare "ok" to misread
    assert table.filter(pl.col("log").str.ends_with("a.mcap"))["thrusters"].to_list() == ["bow group"]
    a_episode = json.loads((out / "a.summary.json").read_text())["episodes"][0]  # what the probability is of
    assert table.filter(pl.col("log").str.ends_with("a.mcap"))["probabilities"].to_list() == [
        f"bow group {a_episode['group_probability']:.2f}"]
    health = dict(part.split(" ") for part in table.filter(pl.col("log").str.ends_with("a.mcap"))["health"][0]
                  .split("; "))  # "bow1 0.77+-0.38" per thruster, from a's summary
    summary_a = json.loads((out / "a.summary.json").read_text())["thruster_health"]
    assert {k: float(v.split("+-")[0]) for k, v in health.items()} == pytest.approx(
        {k: v["effectiveness"] for k, v in summary_a.items()}, abs=0.006)
    assert table["skipped"].to_list() == [True, True] and table["start_utc"].str.starts_with("2025").all()
    assert pl.read_parquet(out / "fleet.parquet").equals(table)
    page = (out / "batch.html").read_text()
    low = page.split("Station-keeping reserve below 1.2x</h2>")[1].split("<h2>")[0]
    for name in ("a", "b"):  # each log's lowest reserve in the table, and batch.html lists it where below 1.2
        reserve = json.loads((out / f"{name}.summary.json").read_text())["reserve"]
        row = table.filter(pl.col("log").str.ends_with(f"{name}.mcap"))
        assert row["reserve_intact_min"][0] == pytest.approx(reserve["intact"]["min"])
        assert row["reserve_worst_single_min"][0] == pytest.approx(reserve["worst_single_failure"]["min"])
        assert row["reserve_worst_single_thruster"][0] == reserve["worst_single_failure"]["thruster"]
        assert (f"{name}.mcap" in low) == (reserve["worst_single_failure"]["min"] < 1.2)

    shutil.copy(sample_path("fault_free_wind_shift"), logs / "b.mcap")  # new content under the old name
    (out / "a.summary.json").unlink()  # as if a run was killed before a's summary was written
    _text, third = run()
    assert third["skipped_up_to_date"] == 0  # both changed: a has no summary, b another input
    _text, forced = run("--force")
    assert forced["skipped_up_to_date"] == 0 and not any(it["skipped"] for it in forced["items"])
    for damaged in ("[]", '{"outputs": 3}', '{"configuration_sha256": null, "outputs": [null]}'):
        (out / "a.summary.json").write_text(damaged)  # an earlier output damaged since: a is analysed again
        _text, again = run()
        assert again["skipped_up_to_date"] == 1 and json.loads((out / "a.summary.json").read_text())["episodes"]


def test_a_batch_on_a_dask_local_cluster_gives_the_process_pools_summaries(tmp_path):
    logs = tmp_path / "fleet"
    logs.mkdir()
    shutil.copy(sample_path("bow2_total"), logs / "a.mcap")
    shutil.copy(sample_path("fault_free"), logs / "b.mcap")
    (logs / "c.mcap").write_bytes(b"\x89MCAP0\r\n" + b"\x00" * 64)  # an error travels back from a worker too
    outs = {}
    for name, extra in (("pool", ["--jobs", "2"]), ("dask", ["--jobs", "2", "--scheduler", "local"])):
        out = tmp_path / name
        result = CliRunner().invoke(app, ["batch", str(logs), "--out", str(out), "--no-report", *extra])
        assert result.exit_code == 1, result.output
        outs[name] = out
    for stem in ("a", "b"):
        pool, dask = (json.loads((outs[k] / f"{stem}.summary.json").read_text()) for k in ("pool", "dask"))
        assert dask["episodes"] == pool["episodes"] and dask["input_sha256"] == pool["input_sha256"]
    assert json.loads((outs["pool"] / "a.summary.json").read_text())["episodes"][0]["group"] == "bow"
    index = json.loads((outs["dask"] / "batch.json").read_text())
    assert [it["status"] for it in index["items"]] == ["ok", "ok", "error"] and "c.mcap" in index["items"][2]["error"]


def test_vessel_files_are_picked_per_log_and_an_unresolved_one_is_that_logs_error(tmp_path):
    """--vessels DIR: the vessel a log names (its metadata, here the simulator's `vessel = osv83`), a
    vessels.toml pattern before it, else the log's folder; a log none of these resolve is an error of its own."""
    from ..conftest import ROOT

    fleet, vessels, out = tmp_path / "fleet", tmp_path / "vessels", tmp_path / "out"
    (fleet / "psv-5").mkdir(parents=True)
    (fleet / "unknown").mkdir()
    vessels.mkdir()
    shutil.copy(ROOT / "pipelines" / "vessels" / "osv83.toml", vessels / "osv83.toml")
    named = fleet / "unknown" / "named.mcap"
    shutil.copy(sample_path("bow1_total"), named)  # names osv83 in its metadata
    orphan = fleet / "unknown" / "orphan.mcap"
    orphan.write_bytes(b"\x89MCAP0\r\n" + b"\x00" * 64)  # names nothing, folder "unknown" has no file
    mapped = fleet / "psv-5" / "mapped.mcap"
    shutil.copy(sample_path("fault_free"), mapped)
    shutil.copy(vessels / "osv83.toml", vessels / "by_pattern.toml")  # the pattern wins over the name in the log
    (vessels / "vessels.toml").write_text('[logs]\n"psv-5/*.mcap" = "by_pattern.toml"\n')
    result = CliRunner().invoke(app, ["batch", str(fleet), "--out", str(out), "--no-report", "--vessels",
                                      str(vessels)])
    assert result.exit_code == 1, result.output
    items = {it["log"].split("/")[-1]: it for it in json.loads((out / "batch.json").read_text())["items"]}
    for name, file in (("named.mcap", "osv83.toml"), ("mapped.mcap", "by_pattern.toml")):
        summary = json.loads((out / items[name]["summary"]).read_text())
        assert summary["vessel_source"] == f"file {vessels / file}" and summary["vessel"] == "OSV-83"
    assert items["orphan.mcap"]["status"] == "error"
    assert "no vessel file found" in items["orphan.mcap"]["error"] and "'unknown'" in items["orphan.mcap"]["error"]
    both = CliRunner().invoke(app, ["batch", str(fleet), "--out", str(out), "--vessel", str(vessels / "osv83.toml"),
                                    "--vessels", str(vessels)])
    assert both.exit_code == 2 and "not both" in both.output


def test_a_log_over_its_time_limit_is_stopped_and_recorded(tmp_path):
    logs, out = tmp_path / "fleet", tmp_path / "out"
    logs.mkdir()
    shutil.copy(sample_path("bow1_total"), logs / "slow.mcap")
    shutil.copy(sample_path("fault_free"), logs / "slower.mcap")
    for jobs in ("1", "2"):  # in this process, and in the pool's workers
        out = tmp_path / f"out{jobs}"
        result = CliRunner().invoke(app, ["batch", str(logs), "--out", str(out), "--time-limit", "0.05",
                                          "--jobs", jobs])
        assert result.exit_code == 2, result.output
        items = json.loads((out / "batch.json").read_text())["items"]
        assert all(it["status"] == "error" and "time limit of 0.05 s" in it["error"] for it in items), items
        assert sorted(p.name for p in out.iterdir()) == ["batch.html", "batch.json", "batch.log", "fleet.csv",
                                                         "fleet.parquet"]


def test_an_empty_folder_is_named_and_the_help_keeps_its_brackets(tmp_path):
    from typer.testing import CliRunner

    from dpfdi_batch.cli import app

    empty = tmp_path / "nothing_here"
    empty.mkdir()
    res = CliRunner().invoke(app, ["batch", str(empty), "--out", str(tmp_path / "out")])
    assert res.exit_code == 2 and f"no *.mcap found in {empty}" in res.output
    shown = CliRunner().invoke(app, ["batch", "--help"], env={"COLUMNS": "240"}).output
    assert "pip install 'dpfdi-batch[dask]'" in shown  # not eaten as console markup


def test_what_a_stopped_run_left_staged_is_dropped_and_nothing_else(tmp_path):
    """A time limit may stop a run between making its probe or staging folder and removing it (seen under load);
    the batch then drops that run's staged files, not another run's, nor any output."""
    from dpfdi_batch.outputset import OutputSet, drop_staged

    stem = "v[1]"
    outputs = OutputSet(tmp_path, stem)  # entered and never left: as an interrupted run leaves it
    outputs.write("windfit.json", b"{}")
    (tmp_path / f".{stem}.probe-abc").write_text("")
    kept = [tmp_path / f"{stem}.summary.json", tmp_path / ".other.probe-1", tmp_path / "other.summary.json"]
    for p in kept:
        p.write_text("")
    drop_staged(tmp_path, stem)
    assert sorted(tmp_path.iterdir()) == sorted(kept)


def test_a_batch_uses_every_core_unless_a_wind_store_needs_name_order(tmp_path):
    cores = len(os.sched_getaffinity(0))
    assert default_workers(100, None) == cores
    assert default_workers(1, None) == 1  # no more processes than logs
    assert default_workers(100, tmp_path / "winds") == 1


def test_the_batch_index_reads_whole_in_a_browser(tmp_path):
    """batch.html as a reader sees it at 1200 px: nothing wider than the window, no block on another, and each log's
    line saying what its summary says (the group found, the input's quality in words)."""
    from ..browser.chromium import chromium, layout

    browser = chromium()
    logs = tmp_path / "logs"
    logs.mkdir()
    for name in ("bow1_total", "fault_free"):
        shutil.copy(sample_path(name), logs / f"{name}.mcap")
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["batch", str(logs), "--out", str(out), "--no-report", "--jobs", "2"])
    assert result.exit_code == 1, result.output
    seen = layout(browser, out / "batch.html", tmp_path)
    assert seen["scroll_width"] <= seen["width"] and not seen["overlaps"]
    summary = json.loads((out / "bow1_total.summary.json").read_text())
    [episode] = summary["episodes"]
    assert episode["thruster"] is None and f"bow group from {episode['detected_at_s']:.0f} s" in seen["text"]
    assert "2 logs: 1 with a thruster failure, 0 could not be analysed" in seen["text"]
