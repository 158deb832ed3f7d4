"""The outside simulator's slow drift rises and falls with the wave groups that move the hull: its phases are the
first-order loads' (MCSimPython's `first_order_loads` takes cos(w t - eps - ...)), not their time reverse."""

from __future__ import annotations

import numpy as np
from scipy.signal import butter, sosfiltfilt

from benchmarks.outside.sim import Waves


class _HeadSea:
    def _relative_incident_angle(self, heading):
        return np.zeros(1)


def _waves(seed: int, components: int = 120) -> Waves:
    """A JONSWAP-like sea around a 10 s peak with a drift coefficient that grows with frequency (as a QTF
    diagonal does), set on the class without MCSimPython's files."""
    rng = np.random.default_rng(seed)
    w = np.linspace(0.3, 1.4, components) + rng.uniform(-0.004, 0.004, components)
    spec = np.exp(-0.5 * ((w - 0.63) / 0.1) ** 2)
    waves = object.__new__(Waves)
    waves.w, waves.amp, waves.eps = w, np.sqrt(2 * spec * np.gradient(w)), rng.uniform(0, 2 * np.pi, components)
    waves.second_order, waves.load = True, _HeadSea()
    q = np.zeros((6, 360, components))
    q[0] = 1e5 * w**2
    waves.qdiag = q
    return waves


def test_the_slow_drift_follows_the_envelope_of_the_waves_the_first_order_loads_see():
    waves = _waves(7)
    t = np.arange(0.0, 3600.0, 0.5)
    z = np.exp(1j * (t[:, None] * waves.w - waves.eps))  # MCSimPython's first-order phase, w t - eps
    elevation = np.real(z @ waves.amp)
    drift = np.array([waves.slow_drift(tt, 0.0)[0] for tt in t])
    low = butter(2, 1 / 60.0, fs=2.0, output="sos")
    other = np.real(np.exp(1j * (t[:, None] * waves.w + waves.eps)) @ waves.amp)  # MCSimPython's drift phase
    slow = sosfiltfilt(low, drift)
    assert np.corrcoef(slow, sosfiltfilt(low, elevation**2))[0, 1] > 0.9
    assert abs(np.corrcoef(slow, sosfiltfilt(low, other**2))[0, 1]) < 0.5
    assert drift.mean() > 0  # a mean drift along the waves, its size unchanged by the phases
