"""The detection model (paper eq. 1-4): eta' = J(psi) nu, M nu' + D nu = T u + tau_wind (+ bias).

States are rows [x, y, psi, u, v, r] (m, m, rad, m/s, m/s, rad/s); every function works on a batch
axis in front, so all windows of a log, or all failure modes, integrate together.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..units import wrap
from .vessel import Vessel

__all__ = ["Model", "derivative", "relative_wind", "simulate", "wind_load", "wind_vector", "wrap"]

WindCurve = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Model:
    """M, D and the wind load of one vessel with a coefficient curve; `wind_scale` = 0.5 rho [A_FW, A_LW, A_LW L_oa]."""

    M: np.ndarray
    D: np.ndarray
    wind_scale: np.ndarray
    wind_curve: WindCurve

    @classmethod
    def of(cls, vessel: Vessel, wind_curve: WindCurve) -> Model:
        return cls(vessel.M, vessel.D, vessel.wind_scale, wind_curve)


def relative_wind(psi, u, v, wind_n, wind_e):
    """Relative wind speed V_rw (m/s) and angle gamma_rw (rad, 0 = head wind) from the earth-frame wind
    velocity (m/s, the direction it moves towards) and the body velocity."""
    return _relative_wind(np.cos(psi), np.sin(psi), u, v, wind_n, wind_e)


def _relative_wind(c, s, u, v, wind_n, wind_e):
    """`relative_wind` from the heading's cosine and sine (the model's step has them already)."""
    wu = c * wind_n + s * wind_e
    wv = -s * wind_n + c * wind_e
    u_rw, v_rw = u - wu, v - wv
    return np.hypot(u_rw, v_rw), -np.arctan2(v_rw, u_rw)


def wind_load(scale: np.ndarray, curve: WindCurve, speed_rw, gamma_rw) -> np.ndarray:
    """tau_wind (N, N, N m) on a trailing axis of 3."""
    return speed_rw[..., None] ** 2 * scale * curve(gamma_rw)


def wind_vector(speed, direction_from):
    """Earth-frame wind velocity (north, east), m/s, from speed and the direction it comes from (rad)."""
    beta = direction_from + np.pi
    return speed * np.cos(beta), speed * np.sin(beta)


def derivative(state: np.ndarray, tau: np.ndarray, wind_ne: np.ndarray, model: Model, Minv: np.ndarray):
    """d/dt of the state under body force `tau` (thrust plus bias, N, N, N m) and earth wind (m/s)."""
    psi, nu = state[..., 2], state[..., 3:6]
    c, s = np.cos(psi), np.sin(psi)
    u, v, r = nu[..., 0], nu[..., 1], nu[..., 2]
    v_rw, g_rw = _relative_wind(c, s, u, v, wind_ne[..., 0], wind_ne[..., 1])
    force = tau + wind_load(model.wind_scale, model.wind_curve, v_rw, g_rw) - nu @ model.D.T
    out = np.empty_like(state)
    out[..., 0] = c * u - s * v
    out[..., 1] = s * u + c * v
    out[..., 2] = r
    out[..., 3:6] = force @ Minv.T
    return out


def simulate(x0: np.ndarray, tau: np.ndarray, wind_ne: np.ndarray, dt: float, model: Model) -> np.ndarray:
    """Integrate from `x0` (B, 6) under per-step forcing `tau` (B, S, 3) and wind (B, S, 2) with Heun's
    method on the sample grid `dt` (s); returns states (B, S, 6), the first row being `x0`.

    The loop runs over the S steps of one window while every window of the batch advances together.
    """
    Minv = np.linalg.inv(model.M)
    B, S = tau.shape[:2]
    out = np.empty((B, S, 6))
    x = np.array(x0, dtype=float)
    out[:, 0] = x
    for k in range(S - 1):
        k1 = derivative(x, tau[:, k], wind_ne[:, k], model, Minv)
        xp = x + dt * k1
        k2 = derivative(xp, tau[:, k + 1], wind_ne[:, k + 1], model, Minv)
        x = x + 0.5 * dt * (k1 + k2)
        out[:, k + 1] = x
    return out
