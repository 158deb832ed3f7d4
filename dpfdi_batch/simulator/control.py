"""The simulated DP controller: PID with wind feed-forward and a grouped pseudo-inverse allocation."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..vessel import Vessel


@dataclass(frozen=True)
class PidGains:
    """Diagonal body-frame gains Kp (N/m, N m/rad), Kd (N s/m...), Ki (N/(m s)...)."""

    kp: np.ndarray
    kd: np.ndarray
    ki: np.ndarray


def pole_placement(vessel: Vessel, periods_s=(100.0, 100.0, 70.0), zeta: float = 0.9) -> PidGains:
    """Gains from the closed-loop natural period of each DOF (Fossen 2011, section 12.2 DP design):
    Kp = m w^2, Kd = 2 zeta w m - d, Ki = Kp w / 10."""
    m, d = np.diag(vessel.M), np.diag(vessel.D)
    w = 2 * np.pi / np.asarray(periods_s)
    kp = m * w**2
    kd = np.maximum(2 * zeta * w * m - d, 0.0)
    return PidGains(kp, kd, kp * w / 10.0)


def allocation_matrix(vessel: Vessel) -> np.ndarray:
    """N x 3 matrix from a body force demand to thruster commands: thrusters of one group share one
    demand; the demand is split by a pseudo-inverse weighted by each group's capacity."""
    groups = vessel.groups
    names = list(dict.fromkeys(groups))
    G = np.array([[1.0 if g == n else 0.0 for n in names] for g in groups])  # N x n_groups
    Bg = vessel.T @ G
    cap = G.T @ vessel.max_thrust_n
    Winv = np.diag(cap**2)
    return G @ Winv @ Bg.T @ np.linalg.pinv(Bg @ Winv @ Bg.T)
