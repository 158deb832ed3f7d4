"""Simulator scenarios: a TOML definition validated into frozen dataclasses."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import PipelineFileError
from ..tomlfile import read_toml
from .physics import TABLE_ROW, TrueWind


@dataclass(frozen=True)
class Failure:
    """Thruster `thruster` delivers `effectiveness` of its command from `onset_s` until `end_s` (None: to the end)."""

    thruster: str
    onset_s: float
    effectiveness: float = 0.0
    end_s: float | None = None


@dataclass(frozen=True)
class SetpointChange:
    """From `t_s` on the DP setpoint is (x_m, y_m, psi_deg)."""

    t_s: float
    x_m: float
    y_m: float
    psi_deg: float


@dataclass(frozen=True)
class Scenario:
    """Everything one simulated run needs; SI units except where a name says deg."""

    name: str
    duration_s: float
    seed: int
    vessel: str = "osv83"
    dt_s: float = 0.2
    start_ns: int = 1_765_000_000_000_000_000
    warmup_s: float = 0.0  # simulated before the log starts and discarded: DP already settled at the first sample
    wind_speed_mps: float = 10.0
    wind_from_deg: float = 40.0
    gust_intensity: float = 0.10
    gust_time_constant_s: float = 20.0
    wind_wander_deg: float = 6.0
    wind_wander_time_constant_s: float = 600.0
    # the vessel's true wind coefficients (Blendermann's parameters; default: his offshore-supply-vessel row,
    # which is also the fit's prior, so a scenario that should test the fit sets other values)
    wind_cdt: float = TABLE_ROW["cdt"]
    wind_cdl_af_bow: float = TABLE_ROW["cdl_af_bow"]
    wind_cdl_af_stern: float = TABLE_ROW["cdl_af_stern"]
    wind_delta: float = TABLE_ROW["delta"]
    wind_sl_over_loa: float = TABLE_ROW["sl_over_loa"]
    # a departure from Blendermann's form, so that a fit of his five parameters is not handed the truth's shape:
    # C_X += a cos 2g, C_Y += b sin 2g, C_N += c sin g (a real vessel's curves follow no one formula)
    wind_departure: tuple[float, float, float] = (0.0, 0.0, 0.0)
    # the real vessel against its vessel file: the simulated hull's M, D and wind areas are the file's times these
    # factors, thruster i delivers thrust_factors[i] of what it is commanded when healthy (empty: all 1), and the
    # DP controller's wind feed-forward uses `feedforward` curves: the vessel's "truth", or the "table" row (the
    # Blendermann offshore-supply row the controller's designer would have had)
    mass_factor: float = 1.0
    damping_factor: float = 1.0
    wind_area_factor: float = 1.0
    thrust_factors: tuple[float, ...] = ()
    feedforward: str = "truth"
    allocation: str = "grouped"  # grouped: thrusters of a vessel-file group share one demand (a main pair gives no
    # yaw moment of its own), clipped at their ratings | redistributed: every thruster its own demand, a tripped
    # one (delivering nothing) deselected and a saturated one's share allocated to the others (fixed azimuths)
    azimuths: str = "fixed"  # fixed: azimuth thrusters stay at their vessel-file angle | turning: the allocation
    # turns them to where it wants their force (at AZIMUTH_RATE_DEG_S), and the log carries their angle
    current_speed_mps: float = 0.0
    current_to_deg: float = 0.0
    drift_force_std_n: tuple[float, float, float] = (4.0e3, 8.0e3, 1.5e5)
    drift_time_constant_s: float = 120.0
    sea_hs_m: float = 0.0  # > 0: a JONSWAP sea of this significant height adds its slowly varying wave drift
    sea_tp_s: float = 0.0  # ...of this peak period (0: 4.8 sqrt(Hs) + 1 s)
    sea_from_deg: float = 0.0  # ...coming from this direction (NED, clockwise from north)
    wave_amplitude_m: float = 0.0
    wave_period_s: float = 8.0
    wave_yaw_amplitude_deg: float = 0.0
    initial_psi_deg: float = 0.0
    setpoints: tuple[SetpointChange, ...] = ()
    failures: tuple[Failure, ...] = ()
    pose_rate_hz: float = 10.0
    command_rate_hz: float = 2.0
    wind_rate_hz: float = 1.0
    gnss_rate_hz: float = 2.0
    heading_rate_hz: float = 5.0
    thruster_setpoint_rate_hz: float = 1.0
    position_noise_m: float = 0.15
    gnss_bias_std_m: float = 0.3
    gnss_bias_time_constant_s: float = 900.0
    heading_noise_deg: float = 0.05
    wind_speed_noise_mps: float = 0.3
    wind_direction_noise_deg: float = 2.0
    jitter_fraction: float = 0.1
    duplicate_probability: float = 0.001
    log_velocity: bool = True
    origin_lat_deg: float = 60.0
    origin_lon_deg: float = 2.0

    def wind_curve(self, frontal_area_m2: float, lateral_area_m2: float):
        """The true wind coefficient curves of the simulated vessel."""
        base = TrueWind(self.wind_cdt, self.wind_cdl_af_bow, self.wind_cdl_af_stern, self.wind_delta,
                        self.wind_sl_over_loa, frontal_area_m2, lateral_area_m2)
        return DepartedWind(base, self.wind_departure) if any(self.wind_departure) else base

    def thrust_factor_array(self, n_thrusters: int) -> np.ndarray:
        """(N,) thrust a healthy thruster delivers per newton commanded."""
        if not self.thrust_factors:
            return np.ones(n_thrusters)
        if len(self.thrust_factors) != n_thrusters:
            raise ValueError(f"scenario {self.name}: truth.thrust_factors has {len(self.thrust_factors)} values, "
                             f"the vessel {n_thrusters} thrusters")
        return np.asarray(self.thrust_factors, dtype=float)


@dataclass(frozen=True)
class DepartedWind:
    """Blendermann's curves plus a smooth departure from his form (Scenario.wind_departure)."""

    base: TrueWind
    departure: tuple[float, float, float]

    def __call__(self, gamma: np.ndarray) -> np.ndarray:
        g = np.asarray(gamma, dtype=float)
        a, b, c = self.departure
        return self.base(g) + np.stack([a * np.cos(2 * g), b * np.sin(2 * g), c * np.sin(g)], axis=-1)


_SECTIONS = {
    "scenario": {"name": "name", "duration_s": "duration_s", "seed": "seed", "vessel": "vessel", "dt_s": "dt_s",
                 "start_ns": "start_ns", "initial_psi_deg": "initial_psi_deg",
                 "warmup_s": "warmup_s"},
    "wind": {"speed_mps": "wind_speed_mps", "from_deg": "wind_from_deg", "gust_intensity": "gust_intensity",
             "gust_time_constant_s": "gust_time_constant_s", "wander_deg": "wind_wander_deg",
             "wander_time_constant_s": "wind_wander_time_constant_s"},
    "wind_coefficients": {"cdt": "wind_cdt", "cdl_af_bow": "wind_cdl_af_bow", "cdl_af_stern": "wind_cdl_af_stern",
                          "delta": "wind_delta", "sl_over_loa": "wind_sl_over_loa", "departure": "wind_departure"},
    "truth": {"mass_factor": "mass_factor", "damping_factor": "damping_factor",
              "wind_area_factor": "wind_area_factor", "thrust_factors": "thrust_factors",
              "feedforward": "feedforward"},
    "current": {"speed_mps": "current_speed_mps", "to_deg": "current_to_deg"},
    "dp": {"azimuths": "azimuths", "allocation": "allocation"},
    "waves": {"drift_force_std_n": "drift_force_std_n", "drift_time_constant_s": "drift_time_constant_s",
              "hs_m": "sea_hs_m", "tp_s": "sea_tp_s", "from_deg": "sea_from_deg",
              "amplitude_m": "wave_amplitude_m", "period_s": "wave_period_s",
              "yaw_amplitude_deg": "wave_yaw_amplitude_deg"},
    "sensors": {"pose_rate_hz": "pose_rate_hz", "command_rate_hz": "command_rate_hz",
                "wind_rate_hz": "wind_rate_hz", "gnss_rate_hz": "gnss_rate_hz",
                "heading_rate_hz": "heading_rate_hz", "thruster_setpoint_rate_hz": "thruster_setpoint_rate_hz",
                "position_noise_m": "position_noise_m", "gnss_bias_std_m": "gnss_bias_std_m",
                "gnss_bias_time_constant_s": "gnss_bias_time_constant_s", "heading_noise_deg": "heading_noise_deg",
                "wind_speed_noise_mps": "wind_speed_noise_mps",
                "wind_direction_noise_deg": "wind_direction_noise_deg", "jitter_fraction": "jitter_fraction",
                "duplicate_probability": "duplicate_probability", "log_velocity": "log_velocity",
                "origin_lat_deg": "origin_lat_deg", "origin_lon_deg": "origin_lon_deg"},
}
_REQUIRED = ("name", "duration_s", "seed")
FEEDFORWARD = ("truth", "table")


def _check_type(name: str, key: str, value, default):
    if isinstance(default, bool):
        ok = isinstance(value, bool)
    elif isinstance(default, (int, float)) and not isinstance(default, bool):
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    elif isinstance(default, tuple):  # an empty default takes a list of any length
        ok = isinstance(value, list) and (not default or len(value) == len(default)) and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
    else:
        ok = isinstance(value, str)
    if not ok:
        raise PipelineFileError(f"{name}: {key} has the wrong type ({value!r})")
    return tuple(float(v) for v in value) if isinstance(default, tuple) else value


def parse_scenario(doc: dict, name: str, **overrides) -> Scenario:
    """Validate a scenario document; unknown sections or keys are errors so typos do not pass silently."""
    defaults = Scenario(name="", duration_s=0.0, seed=0)
    kw: dict = {}
    for section, table in doc.items():
        if section in ("failures", "setpoints"):
            continue
        if section not in _SECTIONS or not isinstance(table, dict):
            raise PipelineFileError(f"{name}: unknown section [{section}]")
        for key, value in table.items():
            if key not in _SECTIONS[section]:
                raise PipelineFileError(f"{name}: unknown key {section}.{key}")
            attr = _SECTIONS[section][key]
            kw[attr] = _check_type(name, f"{section}.{key}", value, getattr(defaults, attr))
    kw.update({k: v for k, v in overrides.items() if v is not None})
    for key in _REQUIRED:
        if key not in kw:
            raise PipelineFileError(f"{name}: missing key scenario.{key}")
    if kw["duration_s"] <= 0:
        raise PipelineFileError(f"{name}: scenario.duration_s must be positive")
    if kw.get("azimuths", "fixed") not in ("fixed", "turning"):
        raise PipelineFileError(f"{name}: dp.azimuths must be one of ['fixed', 'turning']")
    if kw.get("allocation", "grouped") not in ("grouped", "redistributed"):
        raise PipelineFileError(f"{name}: dp.allocation must be one of ['grouped', 'redistributed']")
    if kw.get("allocation") == "redistributed" and kw.get("azimuths") == "turning":
        raise PipelineFileError(f"{name}: dp.allocation = 'redistributed' keeps azimuths at their vessel-file angle; "
                                "it cannot be combined with dp.azimuths = 'turning'")
    if kw.get("feedforward", "truth") not in FEEDFORWARD:
        raise PipelineFileError(f"{name}: truth.feedforward must be one of {list(FEEDFORWARD)}")
    for key in ("mass_factor", "damping_factor", "wind_area_factor"):
        if not 0.5 <= kw.get(key, 1.0) <= 2.0:
            raise PipelineFileError(f"{name}: truth.{key} must be in [0.5, 2]")
    failures = []
    for i, f in enumerate(doc.get("failures", [])):
        try:
            failures.append(Failure(thruster=str(f["thruster"]), onset_s=float(f["onset_s"]),
                                    effectiveness=float(f.get("effectiveness", 0.0)),
                                    end_s=None if f.get("end_s") is None else float(f["end_s"])))
        except (KeyError, TypeError, ValueError) as err:
            raise PipelineFileError(f"{name}: failures[{i}] needs thruster and onset_s ({err})") from err
        if not 0.0 <= failures[-1].effectiveness <= 1.0:
            raise PipelineFileError(f"{name}: failures[{i}].effectiveness must be in [0, 1]")
    setpoints = []
    for i, s in enumerate(doc.get("setpoints", [])):
        try:
            setpoints.append(SetpointChange(float(s["t_s"]), float(s["x_m"]), float(s["y_m"]), float(s["psi_deg"])))
        except (KeyError, TypeError, ValueError) as err:
            raise PipelineFileError(f"{name}: setpoints[{i}] needs t_s, x_m, y_m, psi_deg ({err})") from err
    return Scenario(**kw, failures=tuple(failures), setpoints=tuple(sorted(setpoints, key=lambda s: s.t_s)))


def load_scenario(path, **overrides) -> tuple[Scenario, str]:
    """Read a scenario TOML (path or Traversable); returns the scenario and its text for the log's metadata."""
    doc, text = read_toml(path, PipelineFileError, "scenario")
    return parse_scenario(doc, str(path), **overrides), text
