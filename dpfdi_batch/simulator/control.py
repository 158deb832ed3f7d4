"""The simulated DP controller: PID with wind feed-forward and a grouped pseudo-inverse allocation (azimuth
thrusters at their vessel-file angle, or turned to where the allocation wants their force), or a redistributed
pseudo-inverse that deselects a tripped thruster and allocates a saturated thruster's share to the others."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.vessel import Vessel
from .physics import thrust_columns, vessel_thrust_columns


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
    Bg = vessel_thrust_columns(vessel) @ G
    cap = G.T @ vessel.max_thrust_n
    Winv = np.diag(cap**2)
    return G @ Winv @ Bg.T @ np.linalg.pinv(Bg @ Winv @ Bg.T)


@dataclass(frozen=True)
class TurningAllocation:
    """Allocation with each azimuth thruster as two virtual thrusters (its force along x and along y), so that it
    can be turned: `A` (K x 3) from a body force demand to the virtual forces; `fixed` the virtual index of each
    other thruster, `azimuths` the thruster index of each azimuth and `ax`, `ay` their two virtual indices."""

    A: np.ndarray
    fixed: np.ndarray  # (N,) virtual index per thruster (-1 for azimuths)
    azimuths: np.ndarray
    ax: np.ndarray
    ay: np.ndarray


def turning_allocation(vessel: Vessel) -> TurningAllocation:
    """The grouped, capacity-weighted pseudo-inverse of `allocation_matrix` over virtual thrusters."""
    cols, groups, caps, fixed, azi, ax, ay = [], [], [], [], [], [], []
    for j, th in enumerate(vessel.thrusters):
        if th.kind == "azimuth":
            azi.append(j)
            ax.append(len(cols))
            ay.append(len(cols) + 1)
            cols += [[1.0, 0.0, -th.y_m], [0.0, 1.0, th.x_m]]
            groups += [f"{th.name}.x", f"{th.name}.y"]
            caps += [th.max_thrust_n, th.max_thrust_n]
            fixed.append(-1)
        else:
            fixed.append(len(cols))
            cols.append(list(thrust_columns(th.x_m, th.y_m, th.angle_rad)))
            groups.append(th.group or th.name)
            caps.append(th.max_thrust_n)
    B = np.array(cols).T
    names = list(dict.fromkeys(groups))
    G = np.array([[1.0 if g == n else 0.0 for n in names] for g in groups])
    Bg = B @ G
    Winv = np.diag((G.T @ np.asarray(caps)) ** 2)
    A = G @ Winv @ Bg.T @ np.linalg.pinv(Bg @ Winv @ Bg.T)
    return TurningAllocation(A, np.array(fixed), np.array(azi, dtype=int), np.array(ax, dtype=int),
                             np.array(ay, dtype=int))


def redistributed_allocation(T: np.ndarray, tau: np.ndarray, upper: np.ndarray, lower: np.ndarray,
                             available: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Commands (N,) for body force `tau` (3,): the pseudo-inverse over the `available` thrusters, weighted by
    `weights` (their capacity); a thruster that would pass its limit (`lower` <= u <= `upper`) is held there and
    what it cannot give is allocated again over the others (the redistributed pseudo-inverse), so a saturated
    or deselected thruster's share is not lost while another can still push."""
    u = np.zeros(T.shape[1])
    free = np.asarray(available, dtype=bool).copy()
    for _ in range(T.shape[1]):
        if not free.any():
            break
        rest = tau - T[:, ~free] @ u[~free]
        w2 = weights[free] ** 2
        Tf = T[:, free]
        u[free] = w2 * (Tf.T @ (np.linalg.pinv((Tf * w2) @ Tf.T) @ rest))
        over = free & ((u > upper) | (u < lower))
        if not over.any():
            break
        u[over] = np.clip(u[over], lower[over], upper[over])
        free &= ~over
    return u
