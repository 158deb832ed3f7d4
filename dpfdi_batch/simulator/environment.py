"""Environmental disturbances, generated for a whole run at once: gusty wind, current, wave drift,
wave-frequency motion. All are seeded numpy arrays on the simulation grid."""

from __future__ import annotations

import numpy as np
from scipy.signal import lfilter


def gauss_markov(rng: np.random.Generator, n: int, dt: float, tau: float, std: float, dims: int = 1) -> np.ndarray:
    """Stationary first-order Gauss-Markov process, shape (n, dims): exponential correlation time `tau` (s)."""
    a = np.exp(-dt / tau)
    w = rng.standard_normal((n, dims))
    w[0] = w[0] * std / np.sqrt(1 - a * a)  # stationary start: x0 ~ N(0, std)
    x = lfilter([np.sqrt(1 - a * a) * std], [1.0, -a], w, axis=0)
    return x


def wind_series(rng, n, dt, mean_speed, from_rad, intensity, gust_tau, wander_rad, wander_tau):
    """True wind speed (m/s) and direction it comes from (rad): mean plus Gauss-Markov gusts (turbulence
    intensity `intensity`, Fossen 2011 section 8.1's slowly-varying gust model) and a wandering direction."""
    gust = gauss_markov(rng, n, dt, gust_tau, intensity * mean_speed)[:, 0]
    speed = np.maximum(mean_speed + gust, 0.0)
    direction = from_rad + gauss_markov(rng, n, dt, wander_tau, wander_rad)[:, 0]
    return speed, direction


def wave_motion(rng, t, amplitude_m, period_s, yaw_amplitude_rad):
    """Wave-frequency motion (x, y, psi) added to the measured pose: a sum of five sinusoids around the
    peak period with random phases; zero-mean, so it disturbs the measurement but not the slow dynamics."""
    if amplitude_m == 0 and yaw_amplitude_rad == 0:
        return np.zeros((len(t), 3))
    periods = period_s * np.array([0.8, 0.9, 1.0, 1.12, 1.25])
    weights = np.array([0.5, 0.8, 1.0, 0.8, 0.5])
    weights /= np.sqrt(np.sum(weights**2) / 2)  # unit standard deviation of the sum
    phase = rng.uniform(0, 2 * np.pi, (3, len(periods)))
    omega = 2 * np.pi / periods
    out = np.empty((len(t), 3))
    for j, amp in enumerate((amplitude_m, amplitude_m, yaw_amplitude_rad)):
        out[:, j] = amp * (np.sin(t[:, None] * omega + phase[j]) @ weights)
    return out
