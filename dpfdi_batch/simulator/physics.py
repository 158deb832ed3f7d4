"""The simulated vessel's own physics: its true wind load curves, the force each thruster puts on the hull, the
wind load's scale and angles wrapped to a turn. Written for the simulator alone, so that the benchmark's truth is
not the detector's model (issue 35): a mistake in `dpfdi_batch.model` (its wind curves, its thrust columns) shows
as a misfit against this, not as a shared blind spot. The simulator reads the vessel file's numbers through the
tool's parser (the contract's reader), and none of the model package's physics.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Blendermann's offshore-supply-vessel row: the table a DP vendor's wind feed-forward would use (and a scenario's
# true curves unless it sets its own parameters)
TABLE_ROW = {"cdt": 0.90, "cdl_af_bow": 0.55, "cdl_af_stern": 0.80, "delta": 0.55, "sl_over_loa": 0.05}


def wrap_angle(angle):
    """Radians to (-pi, pi]."""
    return np.pi - np.mod(np.pi - np.asarray(angle), 2.0 * np.pi)


@dataclass(frozen=True)
class TrueWind:
    """The simulated vessel's wind load coefficients [C_X, C_Y, C_N] at relative wind angle gamma (rad, 0: from
    ahead, positive from starboard), in Blendermann's (1994) form with the simulated vessel's own parameters:

        C_X = -CDl_AF(gamma) cos(gamma) / den,  C_Y = CDt sin(gamma) / den,
        C_N = (s_L / L_oa - 0.18 (gamma - pi / 2)) C_Y,
        den = 1 - delta / 2 (1 - CDl / CDt) sin^2(2 gamma),  CDl = CDl_AF A_F / A_L,

    for gamma in [0, pi], mirrored for the port side (C_Y and C_N change sign); CDl_AF is the bow value with the wind
    forward of the beam and the stern value abaft it."""

    cdt: float
    cdl_af_bow: float
    cdl_af_stern: float
    delta: float
    sl_over_loa: float
    frontal_area_m2: float
    lateral_area_m2: float

    def __call__(self, gamma) -> np.ndarray:
        g = np.asarray(gamma, dtype=float)
        side = np.sign(np.sin(g))  # +1 from starboard, -1 from port; 0 dead ahead or astern
        side = np.where(side == 0.0, 1.0, side)
        a = np.abs(np.arctan2(np.sin(g), np.cos(g)))  # the angle off the bow, 0..pi
        forward = np.cos(a) > 0.0
        cdl_af = np.where(forward, self.cdl_af_bow, self.cdl_af_stern)
        cdl = cdl_af * (self.frontal_area_m2 / self.lateral_area_m2)
        den = 1.0 - 0.5 * self.delta * (1.0 - cdl / self.cdt) * np.square(np.sin(2.0 * a))
        c_y = self.cdt * np.sin(a) / den
        c_x = -cdl_af * np.cos(a) / den
        c_n = c_y * (self.sl_over_loa - 0.18 * (a - 0.5 * np.pi))
        return np.stack([c_x, side * c_y, side * c_n], axis=-1)


def thrust_columns(x_m, y_m, angle_rad) -> np.ndarray:
    """(3, N) body force [X, Y, N] per newton of each thruster's thrust, pointing at `angle_rad` from the bow
    (positive to starboard) at (x_m forward, y_m to starboard) of the reference point: N = x Y - y X."""
    x, y, a = (np.asarray(v, dtype=float) for v in (x_m, y_m, angle_rad))
    fx, fy = np.cos(a), np.sin(a)
    return np.stack([fx, fy, x * fy - y * fx])


def vessel_thrust_columns(vessel) -> np.ndarray:
    """(3, N) thrust columns of the vessel file's thrusters at their own angles."""
    ths = vessel.thrusters
    return thrust_columns([th.x_m for th in ths], [th.y_m for th in ths], [th.angle_rad for th in ths])


def wind_load_scale(vessel, area_factor: float = 1.0) -> np.ndarray:
    """(3,) what V_rw^2 [C_X, C_Y, C_N] is multiplied by for the wind load (N, N, N m): half the air density times
    the frontal area, the lateral area, and the lateral area times the length overall (areas x `area_factor`)."""
    rho = vessel.air_density_kg_m3
    af, al = vessel.frontal_area_m2 * area_factor, vessel.lateral_area_m2 * area_factor
    return 0.5 * rho * np.array([af, al, al * vessel.length_overall_m])
