"""The wind fit recovers the simulator's coefficient curves where the voyage covered the angles."""

from dataclasses import replace

import numpy as np
import pytest

from dpfdi_batch.analysis import analyze_voyage
from dpfdi_batch.methods import DEFAULT, PAPER
from dpfdi_batch.runner import load_voyage
from dpfdi_batch.windcoef import Blendermann, FourierWind

from .conftest import make_log


@pytest.fixture(scope="module")
def wandering(tmp_path_factory):
    """30 min fault-free in 14 m/s wind whose direction wanders 20 deg: a wider angle range than DP usually sees."""
    path = make_log(tmp_path_factory.mktemp("wind") / "wander.mcap", scenario={"duration_s": 1800.0, "seed": 8},
                    wind={"speed_mps": 14.0, "from_deg": 60.0, "wander_deg": 20.0})
    return load_voyage(path)[0]


@pytest.mark.parametrize("config", [PAPER, DEFAULT], ids=["no bias", "with bias"])
def test_fitted_curves_recover_the_truth_over_the_covered_range(wandering, config):
    analysis = analyze_voyage(wandering, replace(config, calibration_s=1500.0))
    fit = analysis.fit
    lo, hi = fit.gamma_range_deg_
    assert hi - lo > 25.0
    g = np.deg2rad(np.linspace(lo, hi, 50))
    truth = Blendermann(frontal_area_m2=300.0, lateral_area_m2=900.0)(g)
    err = fit.curve_(g) - truth
    peak = np.abs(truth).max(axis=0)
    rms = np.sqrt(np.mean(err**2, axis=0))
    # C_Y, the load that matters most for station keeping, to within a tenth of its peak
    assert rms[1] < 0.1 * peak[1], (rms, peak)
    # C_X and C_N are weakly identified by DP data (surge wind load is of the order of the wave drift force):
    # there the promise is honest standard errors, the truth within three of them on average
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
