"""The isolation an episode reports takes its evidence up to its end (at most `episode_isolation_windows` windows),
each mode past the first windows with the bias learnt with it in the model, not the one frozen at the onset."""

from dataclasses import replace

import numpy as np

from benchmarks.fdi.matrix import matrix_case
from benchmarks.fdi.run import load_case
from dpfdi_batch.fdi.analysis import _Run, analyze_voyage, mode_biases
from dpfdi_batch.fdi.calibration import bias_samples
from dpfdi_batch.fdi.detection import trailing_bias
from dpfdi_batch.fdi.isolation import posterior_modes
from dpfdi_batch.fdi.methods import METHODS

FIRST_WINDOWS = replace(METHODS["default"], episode_isolation_windows=0, name="first windows only")


def _p(analysis, k: int = 0) -> dict[str, float]:
    return dict(zip(analysis.voyage.vessel.names, analysis.episodes[k].isolation.probabilities, strict=True))


def test_each_mode_learns_the_bias_with_itself_in_the_model(tmp_path):
    """mode_biases is the trailing bias of the equation error with each mode's missing force added, as the second
    failure search learns it, for every mode of the posterior grid at once."""
    voyage = load_case(matrix_case("tune", "psv5-any-stern-loss50-w12-current-s2"), tmp_path)[2]
    config = METHODS["default"]
    a = analyze_voyage(voyage, config)
    cal = a.calibration
    run = _Run(voyage, config, a.model, a.drive, a.window_samples, a.window_step, cal.misfit0, cal.err)
    starts = a.verdicts.starts[::40]
    modes = posterior_modes(np.ones(len(voyage.vessel.names)), config)
    got = mode_biases(run, starts, modes)
    memory, least = bias_samples(config, voyage.dt)
    for m in (0, 7, 23, len(modes) - 1):
        want = trailing_bias(cal.err + a.drive.force(1.0 - modes[m]), voyage.valid, starts, memory, least)
        np.testing.assert_allclose(got[:, m], want, rtol=1e-9, atol=1e-6)
    assert np.abs(got[:, 23] - got[:, 0]).max() > 1e3  # a mode with a thruster at 20 % moves the bias by kN


def test_a_long_episode_keeps_its_thruster_though_the_onset_bias_goes_stale(tmp_path):
    """The PSV-5's stern tunnel at half thrust from 1664 s of an hour in current: over the half hour after, the
    current and wave drift move on, so the bias frozen at the onset explains less and less; held over the whole
    episode, a main thruster at 90 % fits that drift better than the stern loss (main_stbd at p = 1.00). With each
    mode's own bias past the first windows, the whole episode still names the stern tunnel."""
    voyage = load_case(matrix_case("tune", "psv5-any-stern-loss50-w12-current-s2"), tmp_path)[2]
    a = analyze_voyage(voyage, METHODS["default"])
    assert len(a.episodes) == 1 and a.episodes[0].ended_at_s is None
    ep = a.episodes[0]
    assert 1664.0 < ep.detected_at_s < 1664.0 + 90.0
    assert ep.thruster == "stern" and _p(a)["stern"] >= 0.95
    # truth: 0.5 of the stern's hull-specific thrust factor 0.925 of its rating, so 0.46 of its command
    assert abs(ep.effectiveness - 0.46) < 0.2


def test_more_of_the_episode_leans_further_to_the_failed_azimuth(tmp_path):
    """The PSV-5's forward azimuth at half thrust from the log's first minutes, beside the bow tunnel that pushes
    alike: on the episode's first six minutes the two are close to even (0.56 / 0.44 since the sequential test
    detects it 13 s sooner, 0.51 / 0.49 before); on its hour the azimuth's timing with its own command shows and the
    isolation leans to it."""
    voyage = load_case(matrix_case("tune", "psv5-any-azi_fwd-loss50-w12-current-s2"), tmp_path)[2]
    first, whole = analyze_voyage(voyage, FIRST_WINDOWS), analyze_voyage(voyage, METHODS["default"])
    assert len(whole.episodes) == 1 and whole.episodes[0].detected_at_s == first.episodes[0].detected_at_s
    assert abs(_p(first)["azi_fwd"] - _p(first)["bow"]) < 0.15
    assert _p(whole)["azi_fwd"] >= 0.8 and whole.episodes[0].thruster == "azi_fwd"
