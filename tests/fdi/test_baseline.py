"""Thruster health against a vessel's baseline and its trend across voyages: a simulated month with a tunnel
thruster fouling is flagged on the right group, the same month without fouling is not; the batch keeps each
vessel's history and draws it."""

import json

import numpy as np
import polars as pl
import pytest
from typer.testing import CliRunner

from benchmarks.fleet.fouling import measure_month, simulate_month
from dpfdi_batch.cli import app
from dpfdi_batch.fdi.baseline import instrumented_gains, single_group_gains
from dpfdi_batch.fleet.health import TrendRule, merge_history, trends
from dpfdi_batch.model.windcoef import FourierWind
from dpfdi_batch.model.windstore import BASELINE_NAME, baseline_fit
from dpfdi_batch.simulator import resolve_vessel
from dpfdi_batch.simulator.month import month_scenarios

from ..conftest import sample_path

MONTH_SEED = 7  # a weather seed of the benchmark's tuning set (benchmarks/fleet/fouling.py)
SHORT_H = 1 / 3  # 20 min nights


def _month_history(paths) -> pl.DataFrame:
    """Every voyage measured against the first one with a good wind fit, as batch --wind-store does."""
    return measure_month(paths, resolve_vessel("osv83")[0])[3]


@pytest.fixture(scope="module")
def months(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("month")
    fouling = simulate_month(month_scenarios(MONTH_SEED, hours=SHORT_H, thruster="bow1"), tmp / "fouling")
    clean = simulate_month(month_scenarios(MONTH_SEED, hours=SHORT_H, thruster=None), tmp / "clean")
    return _month_history(fouling), _month_history(clean)


def test_a_month_of_bow1_fouling_to_70_percent_is_flagged_on_the_bow_group(months):
    fouling, _ = months
    found = {t.group: t for t in trends(fouling)}
    assert found["bow"].flagged, found["bow"]
    assert "bow1" in found["bow"].thrusters and found["bow"].voyages == 30
    assert 0.08 < found["bow"].decline < 0.35  # the group (bow1 and bow2 alike) loses 15 %
    assert not any(t.flagged for g, t in found.items() if g != "bow")


def test_the_same_month_without_fouling_is_not_flagged(months):
    _, clean = months
    assert not any(t.flagged for t in trends(clean)), trends(clean)


def test_trend_uses_the_latest_baseline_and_needs_enough_voyages():
    def rows(values, baseline, first=0):
        return [{"vessel": "V", "input": f"n{first + k}", "log_start_ns": first + k, "duration_s": 3600.0,
                 "group": "bow", "thrusters": "bow1, bow2", "effectiveness": e, "stderr": 0.05, "load": 0.2,
                 "baseline_voyage": baseline, "baseline_start_ns": 0, "summary": ""} for k, e in enumerate(values)]

    falling = list(np.linspace(1.0, 0.7, 12))
    hist = merge_history(None, rows(falling, "old") + rows([1.0] * 12, "new", first=100))
    (t,) = trends(hist)
    assert t.baseline_voyage == "new" and not t.flagged and t.voyages == 12
    (t,) = trends(merge_history(None, rows(falling, "old")))
    assert t.flagged and t.decline == pytest.approx(0.3, abs=0.01)
    (t,) = trends(merge_history(None, rows(falling[:5], "old")))
    assert not t.flagged and "needed" in t.note
    (t,) = trends(merge_history(None, rows(falling, "old")), TrendRule(decline=0.5))
    assert not t.flagged  # significant, but less than the decline the rule asks for


def test_a_voyage_analysed_again_replaces_its_rows():
    row = {"vessel": "V", "input": "n1", "log_start_ns": 5, "duration_s": 1.0, "group": "bow", "thrusters": "bow1",
           "effectiveness": 0.9, "stderr": 0.1, "load": 0.1, "baseline_voyage": "n0", "baseline_start_ns": 0,
           "summary": ""}
    hist = merge_history(merge_history(None, [row]), [{**row, "effectiveness": 0.8}])
    assert hist.height == 1 and hist["effectiveness"][0] == 0.8


def test_instrumented_gains_undo_the_closed_loop_bias():
    """y = (g - 1) x + w, where x answers w (as DP commands answer the forces that push the vessel) and also
    the instrument z: least squares is biased, two-stage least squares is not."""
    rng = np.random.default_rng(0)
    z = rng.normal(size=5000)
    w = rng.normal(size=5000)
    x = z - 0.8 * w
    y = -0.3 * x + w
    ols = np.linalg.lstsq(x[:, None], y, rcond=None)[0][0]
    iv = instrumented_gains(y, x[:, None], z[:, None])[0]
    assert abs(iv + 0.3) < 0.05 < abs(ols + 0.3)


def test_single_group_gains_match_two_stage_least_squares_and_refuse_a_weak_instrument():
    rng = np.random.default_rng(1)
    Z = rng.normal(size=(4000, 3))
    w = rng.normal(size=4000)
    X = np.column_stack([Z @ [1.0, 0.5, 0.0] - 0.8 * w, rng.normal(size=4000)])  # the second: not moved by Z
    y = -0.2 * X[:, 0] + w
    b = single_group_gains(Z.T @ Z, Z.T @ X, Z.T @ y, (X**2).sum(axis=0))
    assert b[0] == pytest.approx(instrumented_gains(y, X[:, :1], Z)[0])
    assert abs(b[0] + 0.2) < 0.05 and np.isnan(b[1])


def test_pinned_baseline_wins_over_the_earliest_fit(tmp_path):
    store = tmp_path / "store" / "OSV-83"
    store.mkdir(parents=True)
    doc = {"format": "dpfdi.windfit/1", "vessel": "OSV-83", "input": "a.mcap", "log_start_ns": 2, "good": True,
           "order": 1, "theta": [0.0] * FourierWind.n_params(1),
           "covered": {"center_deg": 0, "half_width_deg": 30, "blend_deg": 10},
           "prior_table": [[0.0, 0.0, 0.0]] * 36}
    (store / "2-a.windfit.json").write_text(json.dumps(doc))
    (store / "1-b.windfit.json").write_text(json.dumps({**doc, "input": "b.mcap", "log_start_ns": 1}))
    (store / "0-c.windfit.json").write_text(json.dumps({**doc, "input": "c.mcap", "log_start_ns": 0, "good": False}))
    assert baseline_fit(tmp_path / "store", "OSV-83")[0].input == "b.mcap"  # the earliest good one
    (store / BASELINE_NAME).write_text(json.dumps({**doc, "input": "trial.mcap", "log_start_ns": 9}))
    assert baseline_fit(tmp_path / "store", "OSV-83")[0].input == "trial.mcap"


def test_batch_keeps_each_vessel_health_history_and_draws_it(tmp_path):
    docs = month_scenarios(MONTH_SEED + 1, voyages=4, hours=SHORT_H, thruster="bow1")
    logs = tmp_path / "logs"
    simulate_month(docs[:3], logs)
    out, store = tmp_path / "out", tmp_path / "store"
    runner = CliRunner()
    args = ["batch", str(logs), "--out", str(out), "--wind-store", str(store), "--no-report", "--jobs", "2"]
    r = runner.invoke(app, args)
    assert r.exit_code in (0, 1), r.output
    hist = pl.read_parquet(out / "fleet" / "OSV-83" / "health.parquet")
    assert sorted(set(hist["input"])) == ["night00.mcap", "night01.mcap", "night02.mcap"]
    # the first log runs alone, so the two after it, in parallel, find its fit in the fresh store
    assert set(hist["baseline_voyage"]) == {"night00.mcap"}
    assert set(hist["group"]) == {"bow", "stern", "main"}
    summary = json.loads((out / "night01.summary.json").read_text())
    base = summary["thruster_health_baseline"]
    assert base["voyage"] == "night00.mcap" and base["fit"].endswith("night00.windfit.json")
    assert summary["thruster_health"]["bow1"]["baseline_effectiveness"] == base["groups"]["bow"]["effectiveness"]
    index = json.loads((out / "batch.json").read_text())
    assert {t["group"] for t in index["health_trends"]} == {"bow", "stern", "main"}
    assert all(not t["flagged"] and "10 needed" in t["note"] for t in index["health_trends"])
    table = pl.read_csv(out / "fleet.csv")
    row = table.filter(pl.col("log").str.ends_with("night01.mcap"))["baseline_health"][0]
    assert f"bow {base['groups']['bow']['effectiveness']:.2f}+-" in row
    png = (out / "fleet" / "OSV-83" / "health.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert "data:image/png;base64," in (out / "batch.html").read_text()
    # the next night adds its voyage; a forced re-run replaces rows rather than adding them
    simulate_month(docs[3:], logs)
    assert runner.invoke(app, args).exit_code in (0, 1)
    assert runner.invoke(app, [*args, "--force"]).exit_code in (0, 1)
    hist = pl.read_parquet(out / "fleet" / "OSV-83" / "health.parquet")
    assert hist.height == 4 * 3 and hist["input"].n_unique() == 4


def test_a_thruster_at_half_from_the_first_sample_shows_against_another_voyage(tmp_path):
    """One log cannot see bow1 at 50 % from its first sample (README limits); against the wind curves of another
    voyage of the same hull (fault_free_wind_shift) the bow group comes out degraded and the lowest group."""
    runner = CliRunner()
    assert runner.invoke(app, ["fit-wind", str(sample_path("fault_free_wind_shift")), "--span", "2500", "-o",
                               str(tmp_path)]).exit_code == 0
    fit = tmp_path / "fault_free_wind_shift.windfit.json"
    result = runner.invoke(app, ["analyze", str(sample_path("bow1_degraded_from_start")), "--baseline", str(fit),
                                 "-o", str(tmp_path / "out"), "--no-report", "--no-mcap"])
    assert result.exit_code == 0, result.output
    summary = json.loads((tmp_path / "out" / "bow1_degraded_from_start.summary.json").read_text())
    assert summary["episodes"] == []  # no onset: nothing for detection to see
    groups = summary["thruster_health_baseline"]["groups"]
    bow = groups["bow"]
    assert bow["effectiveness"] < 0.9 and bow["effectiveness"] + 3 * bow["stderr"] < 1.0  # truth 0.75
    others = [g["effectiveness"] for name, g in groups.items() if name != "bow" and g["effectiveness"] is not None]
    assert others and min(others) > bow["effectiveness"] + 0.1
    assert summary["thruster_health"]["bow1"]["baseline_effectiveness"] == bow["effectiveness"]
