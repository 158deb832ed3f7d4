"""model/signals.py's numpy filters give what scipy.signal gives (the tool no longer imports it: start-up time),
on the windows and memories the tool uses and at the edges."""

import numpy as np
import pytest
from scipy.signal import lfilter
from scipy.signal import savgol_filter as scipy_savgol

from dpfdi_batch.model.signals import exponential_mean, savgol_filter


@pytest.mark.parametrize(("window", "deriv", "dt"), [(21, 0, 0.5), (21, 1, 0.5), (5, 1, 0.1), (101, 1, 0.1),
                                                     (41, 0, 0.25)])
def test_savitzky_golay_is_scipys_interp_mode(window, deriv, dt):
    x = np.random.default_rng(window).normal(size=3001).cumsum() + 50.0 * np.sin(np.arange(3001) / 300.0)
    ours, theirs = savgol_filter(x, window, 2, deriv=deriv, delta=dt), scipy_savgol(x, window, 2, deriv=deriv,
                                                                                  delta=dt)
    assert ours == pytest.approx(theirs, rel=1e-9, abs=1e-9 * np.abs(theirs).max())
    assert ours[:window // 2] == pytest.approx(theirs[:window // 2], rel=1e-9, abs=1e-9 * np.abs(theirs).max())


def test_savitzky_golay_refuses_an_even_or_too_long_window():
    with pytest.raises(ValueError, match="odd"):
        savgol_filter(np.zeros(100), 20, 2)
    with pytest.raises(ValueError, match="at most 10"):
        savgol_filter(np.zeros(10), 21, 2)


@pytest.mark.parametrize("factor", [0.5, 0.975, 0.9958, 0.99999])
def test_the_exponential_mean_is_the_first_order_recursion(factor):
    x = np.random.default_rng(3).normal(size=(20000, 3)).cumsum(axis=0)
    start = x[:40].mean(axis=0, keepdims=True)
    theirs = lfilter([1.0 - factor], [1.0, -factor], x, axis=0, zi=factor * start)[0]
    assert exponential_mean(x, factor, start) == pytest.approx(theirs, rel=1e-10, abs=1e-10 * np.abs(theirs).max())


def test_the_exponential_mean_of_nothing_and_of_a_memory_without_end():
    assert exponential_mean(np.zeros((0, 3)), 1.0, np.ones((1, 3))).shape == (0, 3)
    held = exponential_mean(np.arange(6.0)[:, None], 1.0, np.array([[2.0]]))  # c = 1: the start, held
    assert held[:, 0].tolist() == [2.0] * 6
