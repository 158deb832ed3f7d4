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


RHO_WATER, G = 1025.0, 9.81
SEA_COMPONENTS = 80
DRIFT_BLOCK = 20_000  # samples evaluated at once (memory: blocks x components complex numbers)


def jonswap(omega: np.ndarray, hs_m: float, tp_s: float, gamma: float = 3.3) -> np.ndarray:
    """JONSWAP wave spectrum S(omega) (m^2 s / rad), scaled so that 4 sqrt(m0) = hs_m."""
    wp = 2 * np.pi / tp_s
    sigma = np.where(omega <= wp, 0.07, 0.09)
    pm = omega ** -5.0 * np.exp(-1.25 * (wp / omega) ** 4)
    s = pm * gamma ** np.exp(-0.5 * ((omega - wp) / (sigma * wp)) ** 2)
    m0 = float(np.sum(0.5 * (s[1:] + s[:-1]) * np.diff(omega)))  # the trapezoid rule
    return s * (hs_m / 4.0) ** 2 / m0


def drift_coefficients(omega: np.ndarray, length_m: float, beam_m: float, from_rel_rad: float) -> np.ndarray:
    """(N, 3) mean wave-drift force per square metre of wave amplitude (N/m^2, N m/m^2) on a hull in waves coming
    from `from_rel_rad` (0 ahead, pi/2 from starboard): 1/2 rho g times the length it meets (beam ahead, length
    abeam) times a reflection that grows from nothing in waves longer than the hull to all of it in short ones,
    x^4 / (1 + x^4) with x = omega / omega_c, omega_c the frequency of waves as long as the hull. A generic curve,
    not a diffraction result: of the size and sea-state dependence a real hull's drift has."""
    x4 = (omega / np.sqrt(2 * np.pi * G / length_m)) ** 4
    r = 0.5 * RHO_WATER * G * x4 / (1.0 + x4)
    c, s = np.cos(from_rel_rad), np.sin(from_rel_rad)
    return np.stack([-r * beam_m * c, -r * length_m * s, -r * length_m * 0.1 * length_m * np.sin(2 * from_rel_rad)
                     * np.ones_like(s)], axis=1)


def wave_drift(rng, t: np.ndarray, hs_m: float, tp_s: float, from_rel_rad: float, length_m: float,
               beam_m: float) -> np.ndarray:
    """(n, 3) slowly varying second-order wave force on the hull (body frame, N, N, N m) in a JONSWAP sea, by
    Newman's approximation: Q_ij = (D_i + D_j) / 2 of the drift coefficients D, so that the double sum over wave
    pairs, sum_ij a_i a_j Q_ij cos((w_i - w_j) t + e_i - e_j), is Re[(sum_i a_i D_i z_i) conj(sum_j a_j z_j)]
    with z = exp(i (w t + e)): O(N) per sample. Its mean is the mean drift; it wanders with the wave groups."""
    w = np.linspace(0.25, 2.0, SEA_COMPONENTS)
    w = w + rng.uniform(-0.5, 0.5, SEA_COMPONENTS) * (w[1] - w[0])  # no repeat period
    amp = np.sqrt(2.0 * jonswap(w, hs_m, tp_s) * np.gradient(w))
    eps = rng.uniform(0.0, 2 * np.pi, SEA_COMPONENTS)
    d = drift_coefficients(w, length_m, beam_m, from_rel_rad) * amp[:, None]  # (N, 3)
    out = np.empty((len(t), 3))
    for lo in range(0, len(t), DRIFT_BLOCK):
        z = np.exp(1j * (t[lo: lo + DRIFT_BLOCK, None] * w + eps))
        out[lo: lo + DRIFT_BLOCK] = np.real((z @ d) * np.conj(z @ amp)[:, None])
    return out
