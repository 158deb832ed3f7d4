"""The wind fit recovers the simulator's coefficient curves where the voyage covered the angles."""

from dataclasses import replace

import numpy as np
import pytest

from dpfdi_batch.fdi.analysis import analyze_voyage
from dpfdi_batch.fdi.methods import DEFAULT, PAPER
from dpfdi_batch.model.windcoef import Blendermann, FourierWind
from dpfdi_batch.runner import load_voyage

from ..conftest import make_log

# A vessel whose true curves are 10 to 30 % off the Blendermann row the fit starts from (its prior)
TRUTH = {"cdt": 0.78, "cdl_af_bow": 0.45, "cdl_af_stern": 0.70, "delta": 0.65, "sl_over_loa": 0.08}
TRUE_CURVE = Blendermann(*TRUTH.values(), frontal_area_m2=300.0, lateral_area_m2=900.0)
PRIOR_CURVE = Blendermann(frontal_area_m2=300.0, lateral_area_m2=900.0)
PEAK = np.abs(TRUE_CURVE(np.linspace(-np.pi, np.pi, 721))).max(axis=0)


def rms_error(curve, lo_deg, hi_deg) -> np.ndarray:
    """RMS error of C_X, C_Y, C_N against the truth over an angle range, as a fraction of each one's peak."""
    g = np.deg2rad(np.linspace(lo_deg, hi_deg, 50))
    return np.sqrt(np.mean((curve(g) - TRUE_CURVE(g)) ** 2, axis=0)) / PEAK


@pytest.fixture(scope="module")
def wandering(tmp_path_factory):
    """30 min fault-free in 14 m/s wind whose direction wanders 20 deg: a wider angle range than DP usually sees."""
    path = make_log(tmp_path_factory.mktemp("wind") / "wander.mcap", scenario={"duration_s": 1800.0, "seed": 8},
                    wind={"speed_mps": 14.0, "from_deg": 60.0, "wander_deg": 20.0}, wind_coefficients=TRUTH)
    return load_voyage(path)[0]


@pytest.mark.parametrize("config", [PAPER, DEFAULT], ids=["no bias", "with bias"])
def test_fitted_curves_recover_the_truth_over_the_covered_range(wandering, config):
    analysis = analyze_voyage(wandering, replace(config, calibration="leading", calibration_s=1500.0))  # that span
    fit = analysis.fit
    lo, hi = fit.gamma_range_deg_
    assert hi - lo > 25.0
    g = np.deg2rad(np.linspace(lo, hi, 50))
    err = fit.curve_(g) - TRUE_CURVE(g)
    rms, rms_prior = rms_error(fit.curve_, lo, hi), rms_error(PRIOR_CURVE, lo, hi)
    # C_Y and C_N, the loads that matter most for station keeping, to within a tenth of their peak, and learnt
    # from the data: at most half the prior's error
    assert np.all(rms[1:] < 0.1) and np.all(rms[1:] < 0.5 * rms_prior[1:]), (rms, rms_prior)
    # C_X is weakly identified by DP data (the surge wind load is of the order of the wave drift force, and with
    # a bias force its level is confounded with it): there the promise is honest standard errors, the truth
    # within three of them on average
    sd = fit.coefficient_std(g)
    assert np.all(sd > 0) and np.all(np.isfinite(sd))
    assert np.all(np.mean(np.abs(err) / sd, axis=0) < 3.0)
    assert analysis.validation.windows >= 2 and analysis.validation.position_rms_m < 5.0


def test_outside_the_covered_range_the_prior_is_used(wandering):
    fit = analyze_voyage(wandering, DEFAULT).fit
    far = np.deg2rad(np.array([fit.gamma_range_deg_[1] + 60.0, fit.gamma_range_deg_[0] - 60.0]))
    np.testing.assert_allclose(fit.curve_(far), fit.curve_.prior(far))
    assert fit.curve_.weight(far).max() == 0.0


def test_fourier_prior_represents_blendermann():
    b = Blendermann()
    g = np.linspace(-np.pi, np.pi, 721)
    err = FourierWind.project(b, 5)(g) - b(g)
    assert np.sqrt(np.mean(err**2)) < 0.01


def test_the_blendermann_form_recovers_all_three_curves(wandering):
    """Five shared parameters instead of sixteen free coefficients: with the bias force, C_X as well."""
    cfg = replace(DEFAULT, calibration="leading", calibration_s=1500.0, wind=replace(DEFAULT.wind, form="blendermann"))
    fit = analyze_voyage(wandering, cfg).fit
    lo, hi = fit.gamma_range_deg_
    rms, rms_prior = rms_error(fit.curve_, lo, hi), rms_error(PRIOR_CURVE, lo, hi)
    assert fit.form_ == "blendermann"
    assert np.all(rms < 0.1) and np.all(rms[1:] < 0.5 * rms_prior[1:]), (rms, rms_prior)
    g = np.deg2rad(np.linspace(lo, hi, 50))
    assert np.all(np.mean(np.abs(fit.curve_(g) - TRUE_CURVE(g)) / fit.coefficient_std(g), axis=0) < 3.0)


def test_a_narrow_wind_fit_is_a_warning_only_where_the_log_leaves_its_angles():
    """DP holds heading in a steady wind, so most fits cover a few tens of degrees: that alone is no warning.
    When the wind veers so that much of the log lies outside the fitted angles, the model runs on the prior there,
    and the summary says so."""
    import polars as pl

    from dpfdi_batch.fdi.calibration import calibrate_voyage, fit_warnings

    from ..conftest import sample_path

    voyage, _ = load_voyage(sample_path("fault_free"))
    fit = calibrate_voyage(voyage, DEFAULT).fit
    assert any("covered only" in f for f in fit.flags_) and fit_warnings(fit, voyage) == []
    half = voyage.frame.height // 2
    veered = voyage.frame.with_columns(pl.when(pl.int_range(pl.len()) >= half)
                                       .then(pl.col("wind_from_rad") + np.deg2rad(60.0))
                                       .otherwise(pl.col("wind_from_rad")).alias("wind_from_rad"))
    warned = fit_warnings(fit, replace(voyage, frame=veered))
    assert len(warned) == 1 and "of the log lay outside that range" in warned[0]
    share = int(warned[0].split("; ")[-1].split("%")[0])
    assert 45 <= share <= 55  # the veered half


@pytest.fixture(scope="module")
def failure_in_a_wander(tmp_path_factory):
    """The wandering wind of `wandering`, with bow1 (36 % of its rating) dead from 700 s to 1100 s."""
    path = make_log(tmp_path_factory.mktemp("wind") / "fail.mcap", scenario={"duration_s": 1800.0, "seed": 8},
                    wind={"speed_mps": 14.0, "from_deg": 60.0, "wander_deg": 20.0}, wind_coefficients=TRUTH,
                    failures=[{"thruster": "bow1", "onset_s": 700.0, "effectiveness": 0.0, "end_s": 1100.0}])
    return load_voyage(path)[0]


def test_a_failure_inside_the_fit_span_does_not_bend_the_curves(failure_in_a_wander):
    """The whole-log calibration fits the wind over the failure too. Blendermann's five parameters cannot take up a
    bow thruster's missing force at the angles the wind wandered through while it was dead; an order-5 Fourier
    curve can, and did: its C_N came out off by 65 % of its peak and the failure was never raised (since 2026-12-15's
    eighth change its bent curves raise a false episode at 1609 s instead, long after the thruster was back)."""
    analysis = analyze_voyage(failure_in_a_wander, DEFAULT)
    lo, hi = analysis.fit.gamma_range_deg_
    assert np.all(rms_error(analysis.fit.curve_, lo, hi)[1:] < 0.1)
    found = [(e.detected_at_s, e.ended_at_s, e.group) for e in analysis.episodes]
    assert len(found) == 1 and 700.0 < found[0][0] < 760.0 and found[0][2] == "bow", found
    assert found[0][1] is not None and abs(found[0][1] - 1100.0) < 60.0, found
    fourier = analyze_voyage(failure_in_a_wander, replace(DEFAULT, wind=replace(DEFAULT.wind, form="fourier")))
    assert rms_error(fourier.fit.curve_, *fourier.fit.gamma_range_deg_)[2] > 0.3
    assert not [e for e in fourier.episodes if e.detected_at_s < 1100.0 + 60.0], fourier.episodes
