"""The outside hulls: MCSimPython's 6-DOF DP models at full scale, their thruster layouts and our vessel files.

CSAD (C/S Arctic Drillship) is a 1:90 model in MCSimPython's data; it runs at model scale and every quantity crossing
into it is Froude-scaled (forces by 90^3, moments by 90^4, time and speed by 90^0.5). R/V Gunnerus is full scale.
The vessel file each hull gets (`vessel_toml`) is what a DP engineer would be handed, not the simulator's matrices:
the hull's surge, sway and yaw terms with documented offsets, rounded to three figures, and no roll or pitch.
"""

from __future__ import annotations

import contextlib
import io
import json
from dataclasses import dataclass
from functools import cached_property

import numpy as np

DOF3 = np.ix_([0, 1, 5], [0, 1, 5])


@dataclass(frozen=True)
class Thruster:
    name: str
    kind: str  # azimuth | tunnel
    x_m: float
    y_m: float
    max_thrust_n: float
    angle_deg: float = 0.0  # a tunnel's direction of thrust; an azimuth's resting angle


@dataclass(frozen=True)
class Hull:
    """One outside hull: which MCSimPython model, at which Froude scale, with which thrusters and wind areas."""

    key: str
    display: str
    scale: float
    thrusters: tuple[Thruster, ...]
    frontal_area_m2: float
    lateral_area_m2: float
    length_overall_m: float
    beam_m: float
    draught_m: float
    mass_offsets: tuple[float, float, float]  # vessel file's M diagonal against the hull's (surge, sway, yaw)
    damping_offsets: tuple[float, float, float]
    source: str  # where the thruster layout comes from
    bandwidth_rad_s: float = 0.06  # the DP controller's surge and sway bandwidth (yaw 4/3 of it)
    wave_filter_rad_s: float = 0.25  # its low-pass on the measured pose, below the waves' frequencies

    def model(self, dt_model_s: float):
        """A fresh MCSimPython hull at its own scale, integrated with RK4 at `dt_model_s`."""
        from MCSimPython.simulator import csad, gunnerus

        if self.key == "csad":
            return csad.CSAD_DP_6DOF(dt_model_s, method="RK4")
        return gunnerus.RVG_DP_6DOF(dt_model_s, method="RK4")

    @cached_property
    def config_file(self) -> str:
        return self.model(0.01)._config_file

    @cached_property
    def matrices_3dof(self) -> tuple[np.ndarray, np.ndarray]:
        """(M, D) of surge, sway and yaw at full scale, SI: what the 6-DOF hull uses, reduced to three DOF."""
        with contextlib.redirect_stdout(io.StringIO()):
            hull = self.model(0.01)
        lam = self.scale
        sm = np.array([[3, 3, 4], [3, 3, 4], [4, 4, 5]], dtype=float)
        return hull._M[DOF3] * lam ** sm, hull._D[DOF3] * lam ** (sm - 0.5)

    @cached_property
    def principal(self) -> dict:
        with open(self.config_file) as f:
            main = json.load(f)["main"]
        return {"mass_kg": main["m"] * self.scale ** 3, "lpp_m": main["Lpp"] * self.scale}

    def vessel_toml(self) -> str:
        """The vessel file of contract section 2 for this hull, with the offsets the docstring names."""
        M, D = self.matrices_3dof
        M = M.copy()
        D = D.copy()
        for i in range(3):
            M[i, i] *= self.mass_offsets[i]
            D[i, i] *= self.damping_offsets[i]
        rows = lambda A: "[" + ", ".join("[" + ", ".join(f"{v:.3g}" for v in r) + "]" for r in A) + "]"  # noqa: E731
        p = self.principal
        out = [f"# {self.display}: MCSimPython's hull at full scale (benchmarks/outside/hulls.py). M and D are the",
               "# hull's surge, sway and yaw terms with the diagonal off by"
               f" {', '.join(f'{o:g}' for o in self.mass_offsets)} (M) and",
               f"# {', '.join(f'{o:g}' for o in self.damping_offsets)} (D), rounded: a vessel file is never the hull.",
               f"# Thrusters: {self.source}",
               "[vessel]", f'name = "{self.display}"', f"mass_kg = {p['mass_kg']:.4g}",
               f"length_pp_m = {p['lpp_m']:.4g}", f"length_overall_m = {self.length_overall_m:g}",
               f"beam_m = {self.beam_m:g}", f"draught_m = {self.draught_m:g}",
               "[model]", f"M = {rows(M)}", f"D = {rows(D)}",
               "[wind]", "air_density_kg_m3 = 1.226", f"frontal_area_m2 = {self.frontal_area_m2:g}",
               f"lateral_area_m2 = {self.lateral_area_m2:g}"]
        for th in self.thrusters:
            out += ["[[thrusters]]", f'name = "{th.name}"', f'kind = "{th.kind}"', f"x_m = {th.x_m:.4g}",
                    f"y_m = {th.y_m:.4g}", f"angle_deg = {th.angle_deg:g}", f"max_thrust_n = {th.max_thrust_n:.4g}"]
        return "\n".join(out) + "\n"


def _csad() -> Hull:
    # MCSimPython's CSAD thruster data (vessel_data/CSAD/thruster_data.py): six azimuths, 1.5 N each at model scale
    lx = np.array([1.0678, 0.9344, 0.9344, -1.1644, -0.9911, -0.9911])
    ly = np.array([0.0, 0.11, -0.11, 0.0, -0.1644, 0.1644])
    names = ("azi_bow", "azi_fwd_port", "azi_fwd_stbd", "azi_aft", "azi_aft_port", "azi_aft_stbd")
    lam = 90.0
    rest = (90.0, 45.0, 135.0, 270.0, 225.0, 315.0)  # a vessel file's nominal angles; the log says where they point
    ths = tuple(Thruster(n, "azimuth", float(x * lam), float(y * lam), 1.5 * lam ** 3, a)
                for n, x, y, a in zip(names, lx, ly, rest, strict=True))
    return Hull("csad", "CSAD-232", lam, ths, frontal_area_m2=1300.0, lateral_area_m2=5800.0,
                length_overall_m=240.0, beam_m=40.0, draught_m=12.0, mass_offsets=(1.06, 0.94, 1.08),
                damping_offsets=(0.90, 1.12, 0.92),
                source="MCSimPython's CSAD thruster data (positions and 1.5 N rating) Froude-scaled by 90")


def _gunnerus() -> Hull:
    ths = (Thruster("bow_tunnel", "tunnel", 13.5, 0.0, 3.0e4, 90.0),
           Thruster("azi_port", "azimuth", -14.5, -2.7, 7.0e4),
           Thruster("azi_stbd", "azimuth", -14.5, 2.7, 7.0e4))
    return Hull("gunnerus", "RV-Gunnerus", 1.0, ths, frontal_area_m2=75.0, lateral_area_m2=210.0,
                length_overall_m=36.25, beam_m=9.6, draught_m=2.8, mass_offsets=(0.95, 1.07, 0.93),
                damping_offsets=(1.10, 0.90, 1.08), bandwidth_rad_s=0.15, wave_filter_rad_s=0.5,
                source="NTNU's public description of R/V Gunnerus (two aft azimuths, one bow tunnel); positions "
                       "and ratings (70 kN, 30 kN) are our estimates from its size and 500 kW / 200 kW drives")


HULLS = {"csad": _csad(), "gunnerus": _gunnerus()}
