"""Saved wind fits: written beside the summary, read back exactly, and reused by a later voyage of the vessel."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from dpfdi_batch.cli import app
from dpfdi_batch.errors import WindFitFileError
from dpfdi_batch.fdi.analysis import analyze_voyage
from dpfdi_batch.fdi.methods import DEFAULT
from dpfdi_batch.model.windstore import last_good_fit, load_fit
from dpfdi_batch.runner import analyze_file, load_voyage

from ..conftest import make_log
from .test_windfit import PRIOR_CURVE, TRUTH, rms_error


@pytest.fixture(scope="module")
def two_voyages(tmp_path_factory):
    """A first voyage whose wind direction wanders 20 deg (a span that identifies the curves, as a sea trial
    would), then a DP voyage of 25 min at one heading, seeing other relative angles."""
    tmp = tmp_path_factory.mktemp("store")
    first = make_log(tmp / "first.mcap", scenario={"duration_s": 1800.0, "seed": 8},
                     wind={"speed_mps": 14.0, "from_deg": 60.0, "wander_deg": 20.0}, wind_coefficients=TRUTH)
    second = make_log(tmp / "second.mcap", scenario={"duration_s": 1500.0, "seed": 9,
                                                     "start_ns": 1_765_100_000_000_000_000},
                      wind={"speed_mps": 14.0, "from_deg": 150.0}, wind_coefficients=TRUTH)
    return tmp, first, second


def test_saved_fit_reads_back_to_the_same_curves(two_voyages, tmp_path):
    _, first, _ = two_voyages
    result = analyze_file(first, tmp_path, report=False, annotated=False)
    assert f"{first.stem}.windfit.json" in result.summary["outputs"]
    saved = load_fit(tmp_path / f"{first.stem}.windfit.json")
    g = np.deg2rad(np.linspace(-180.0, 180.0, 361))
    np.testing.assert_allclose(saved.curve(g), result.analysis.fit.curve_(g), atol=1e-3)
    assert saved.good and saved.vessel == "OSV-83" and saved.input == "first.mcap"


def test_a_later_voyage_starts_from_the_vessel_last_good_fit(two_voyages, tmp_path):
    """The second voyage sees other angles; with the store its curves over the first voyage's angles are the first
    voyage's fit, nearer the truth than the table row that is the prior without a store."""
    _, first, second = two_voyages
    store = tmp_path / "store"
    runner = CliRunner()
    r1 = runner.invoke(app, ["fit-wind", str(first), "--span", "1500", "--wind-store", str(store)])
    assert r1.exit_code == 0, r1.output
    assert "added to the wind store" in r1.output
    (stored,) = (store / "OSV-83").glob("*.windfit.json")
    r2 = runner.invoke(app, ["analyze", str(second), "--out", str(tmp_path / "b"), "--wind-store", str(store),
                             "--no-report", "--no-mcap"])
    assert r2.exit_code == 0, r2.output
    assert "last good fit of this vessel: first.mcap" in r2.output
    summary = json.loads((tmp_path / "b" / "second.summary.json").read_text())
    assert summary["wind_fit"]["prior"].startswith("last good fit of this vessel: first.mcap")
    assert summary["wind_fit"]["prior"].endswith(str(stored))

    lo, hi = json.loads(stored.read_text())["gamma_range_deg"]
    with_store = load_fit(tmp_path / "b" / "second.windfit.json").curve
    without_store = analyze_voyage(load_voyage(second)[0], DEFAULT).fit.curve_
    assert with_store.weight(np.deg2rad(np.linspace(lo, hi, 20))).max() == 0.0  # outside the second's own range
    err_with, err_without = rms_error(with_store, lo, hi), rms_error(without_store, lo, hi)
    np.testing.assert_allclose(err_without, rms_error(PRIOR_CURVE, lo, hi), atol=0.02)
    # C_Y and C_N carried over from the first voyage: well under the error of the table row
    assert np.all(err_with[1:] < 0.6 * err_without[1:]), (err_with, err_without)


def test_a_bad_file_in_the_store_is_skipped_with_a_warning(two_voyages, tmp_path):
    _, first, _ = two_voyages
    folder = tmp_path / "store" / "OSV-83"
    folder.mkdir(parents=True)
    (folder / "20250101T000000Z-broken.windfit.json").write_text('{"format": "dpfdi.windfit/1", "order": 5')
    result = analyze_file(first, tmp_path / "out", report=False, annotated=False, wind_store=tmp_path / "store")
    assert result.summary["status"] == "degraded"
    assert any("broken.windfit.json" in w for w in result.summary["warnings"])
    assert result.summary["wind_fit"]["prior"].startswith("Blendermann")
    # the voyage's own good fit joined the store all the same
    saved, warnings = last_good_fit(tmp_path / "store", "OSV-83", 1_800_000_000_000_000_000, "other.mcap")
    assert saved is not None and saved.input == "first.mcap" and len(warnings) == 1


def test_load_fit_names_the_file_and_the_problem(tmp_path):
    bad = tmp_path / "x.windfit.json"
    bad.write_text(json.dumps({"format": "dpfdi.windfit/1", "order": 5, "covered": {}, "theta": [1, 2]}))
    with pytest.raises(WindFitFileError, match=r"x\.windfit\.json"):
        load_fit(bad)
    bad.write_text("[]")
    with pytest.raises(WindFitFileError, match="format"):
        load_fit(bad)
