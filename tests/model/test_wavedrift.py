"""The slow wave drift learnt from a log's wave-frequency motion: found where the drift follows the wave groups,
refused where it does not, and an input of the model like any other force."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from dpfdi_batch.fdi.detection import equation_error, make_drive
from dpfdi_batch.model.dynamics import Model
from dpfdi_batch.model.signals import moving_average
from dpfdi_batch.model.wavedrift import SLOW_S, envelope_regressors, fit_wave_drift
from dpfdi_batch.model.windcoef import NoWind
from dpfdi_batch.model.windows import predict

DT = 0.5


def _grouped_sea(seed: int, n: int):
    """Body velocities (n, 3) with a 9 s wave motion whose amplitude comes in groups of minutes, and the groups'
    envelope squared (n,): what Newman's drift goes with."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * DT
    groups = 1.0 + 0.6 * np.sin(2 * np.pi * t / 310.0 + 1.0) * np.sin(2 * np.pi * t / 97.0)
    wave = groups * np.sin(2 * np.pi * t / 9.0)
    nu = np.column_stack([0.05 * wave, 0.02 * wave, 1e-4 * wave]) + rng.normal(0, [0.005, 0.005, 1e-5], (n, 3))
    return nu, groups**2


def test_a_drift_that_follows_the_wave_groups_is_learnt_and_predicts_the_held_back_part():
    n = int(4 * 3600 / DT)
    nu, envelope = _grouped_sea(3, n)
    rng = np.random.default_rng(4)
    drift = 2e5 * (envelope - envelope.mean())
    err = np.column_stack([drift, rng.normal(0, 1e4, n), 1e6 + rng.normal(0, 1e5, n)])  # sway, yaw: noise only
    X = envelope_regressors(nu, DT)
    first = np.arange(n) < n // 2
    fit = fit_wave_drift(err, X, first, ~first, DT, min_r2=0.1)
    assert fit.r2[0] > 0.8 and list(fit.used) == [True, False, False]
    assert np.all(fit.coef[:, 1:] == 0)
    assert not fit_wave_drift(err, X, first, ~first, DT, min_r2=0.1, axes=(False, True, True)).used.any()
    later = ~first & (np.arange(n) > n // 2 + int(SLOW_S / DT))
    slow = moving_average(drift, int(SLOW_S / DT))
    predicted = moving_average(fit.force(X, DT)[:, 0], int(SLOW_S / DT))
    assert np.std(slow[later] - predicted[later]) < 0.4 * np.std(slow[later])


def test_a_drift_the_wave_motion_does_not_carry_is_refused():
    n = int(2 * 3600 / DT)
    nu, _ = _grouped_sea(5, n)
    rng = np.random.default_rng(6)
    slow_wander = np.convolve(rng.normal(0, 1e5, n), np.ones(240) / 240 ** 0.5, mode="same")  # its own groups
    err = np.column_stack([slow_wander, slow_wander, slow_wander])
    first = np.arange(n) < n // 2
    fit = fit_wave_drift(err, envelope_regressors(nu, DT), first, ~first, DT, min_r2=0.1)
    assert not fit.used.any() and np.all(fit.force(envelope_regressors(nu, DT), DT) == 0)


def test_the_drift_is_a_force_of_the_model_and_leaves_the_equation_error(vessel):
    """A drive's drift moves a window's prediction exactly as a bias of the same force does, and the equation error
    is less that force."""
    n, N = 400, vessel.T.shape[1]
    rng = np.random.default_rng(7)
    model = Model.of(vessel, NoWind())
    eta, nu = rng.normal(0, 0.1, (n, 3)), rng.normal(0, 0.01, (n, 3))
    drive = make_drive(np.arange(n) * DT, eta, nu, rng.uniform(0, 1e4, (n, N)), np.zeros((n, 2)), vessel.T, DT,
                       "measured")
    force = np.array([3e4, -2e4, 5e5])
    with_drift = replace(drive, drift=np.tile(force, (n, 1)))
    starts = np.array([0, 50, 200])
    healthy = np.ones((1, N))
    a = predict(model, with_drift, starts, 61, healthy)
    b = predict(model, drive, starts, 61, healthy, np.tile(force, (len(starts), 1)))
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(equation_error(model, with_drift), equation_error(model, drive) - force, atol=1e-6)


def test_the_sequential_tests_take_the_drift_ratios_only_on_a_log_whose_drift_model_is_used(vessel):
    from dpfdi_batch.fdi.calibration import drifting_tests
    from dpfdi_batch.fdi.methods import DEFAULT

    n, N = 100, vessel.T.shape[1]
    plain = make_drive(np.arange(n) * DT, np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, N)), np.zeros((n, 2)),
                       vessel.T, DT, "measured")
    drifting = replace(plain, drift=np.zeros((n, 3)))  # what with_wave_drift gives where an axis kept the drift
    config = replace(DEFAULT, wave_drift=True, wave_drift_glr_ratios=(5.5, 13.0))
    rough = drifting_tests(config, drifting)
    assert (rough.glr_ratio, rough.slow_glr_ratio) == (5.5, 13.0)
    assert drifting_tests(config, plain) == config
    no_ratios = replace(config, wave_drift_glr_ratios=())
    assert drifting_tests(no_ratios, drifting) == no_ratios
