"""The vessel description (contract section 2): loading, validation and the thruster matrix T."""

from __future__ import annotations

import difflib
import tomllib
from dataclasses import dataclass

import numpy as np

from ..errors import VesselFileError
from ..tomlfile import read_toml

THRUSTER_KINDS = ("tunnel", "main", "azimuth")


def thrust_force(thrust: np.ndarray, T: np.ndarray, columns: np.ndarray | None = None,
                 effectiveness: np.ndarray | None = None) -> np.ndarray:
    """Body force (n, 3) of commands (n, N): through the fixed configuration T (3, N), or sample by sample through
    `columns` (n, 3, N) where azimuth angles were logged; `effectiveness` (N,) scales each thruster's command."""
    u = thrust if effectiveness is None else thrust * effectiveness
    return u @ T.T if columns is None else np.einsum("tn,tkn->tk", u, columns)


def thrust_forces_each(thrust: np.ndarray, T: np.ndarray, columns: np.ndarray | None = None) -> np.ndarray:
    """Each thruster's body force alone (N, n, 3): thrust_force with only that thruster's command, for all at once."""
    return np.einsum("tn,kn->ntk", thrust, T) if columns is None else np.einsum("tn,tkn->ntk", thrust, columns)


@dataclass(frozen=True)
class Thruster:
    """One fixed-direction thruster; `angle_rad` is the direction of thrust for a positive command."""

    name: str
    kind: str
    x_m: float
    y_m: float
    angle_rad: float
    max_thrust_n: float
    group: str | None = None
    max_astern_thrust_n: float | None = None  # contract 1.2: the largest thrust for a negative command (None: the
    # vessel file does not say, so max_thrust_n)

    @property
    def astern_n(self) -> float:
        """The largest thrust of a negative command, N."""
        return self.max_thrust_n if self.max_astern_thrust_n is None else self.max_astern_thrust_n

    @property
    def column(self) -> np.ndarray:
        """Its column of T: force per newton of thrust, [X, Y, N] (N, N, N m)."""
        a = self.angle_rad
        return np.array([np.cos(a), np.sin(a), self.x_m * np.sin(a) - self.y_m * np.cos(a)])


@dataclass(frozen=True)
class Vessel:
    """Rigid-body and wind parameters plus thrusters, all SI, about the reference point."""

    name: str
    mass_kg: float
    length_pp_m: float
    length_overall_m: float
    beam_m: float
    draught_m: float
    M: np.ndarray
    D: np.ndarray
    air_density_kg_m3: float
    frontal_area_m2: float
    lateral_area_m2: float
    thrusters: tuple[Thruster, ...]
    source: str = ""
    warnings: tuple[str, ...] = ()  # what the file holds that this tool does not read (keys a later version adds)

    @property
    def T(self) -> np.ndarray:
        """Thruster configuration matrix, 3 x N."""
        return np.stack([t.column for t in self.thrusters], axis=1)

    def columns_at(self, angles_rad: np.ndarray) -> np.ndarray:
        """The configuration per sample (n, 3, N): each thruster's column at its logged direction of thrust
        (rad, vessel-file convention), the file's own angle where `angles_rad` is NaN."""
        fixed = np.array([t.angle_rad for t in self.thrusters])
        a = np.where(np.isfinite(angles_rad), angles_rad, fixed)
        x, y = np.array([t.x_m for t in self.thrusters]), np.array([t.y_m for t in self.thrusters])
        c, s = np.cos(a), np.sin(a)
        return np.stack([c, s, x * s - y * c], axis=1)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(t.name for t in self.thrusters)

    @property
    def max_thrust_n(self) -> np.ndarray:
        return np.array([t.max_thrust_n for t in self.thrusters])

    @property
    def groups(self) -> tuple[str, ...]:
        """Group of each thruster; an ungrouped thruster is a group of its own name."""
        return tuple(t.group or t.name for t in self.thrusters)

    @property
    def wind_scale(self) -> np.ndarray:
        """0.5 rho [A_FW, A_LW, A_LW L_oa]: multiply by V_rw^2 C to get the wind load (N, N, N m)."""
        a = 0.5 * self.air_density_kg_m3
        return a * np.array(
            [self.frontal_area_m2, self.lateral_area_m2, self.lateral_area_m2 * self.length_overall_m]
        )


def _get(table: dict, key: str, where: str, path: str, kind=float):
    if key not in table:
        raise VesselFileError(f"{path}: missing key {where}{key}")
    value = table[key]
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise VesselFileError(f"{path}: {where}{key} must be a number, got {value!r}")
        if not np.isfinite(value):
            raise VesselFileError(f"{path}: {where}{key} must be finite, got {value!r}")
        return float(value)
    if not isinstance(value, kind):
        raise VesselFileError(f"{path}: {where}{key} must be a {kind.__name__}, got {value!r}")
    return value


def _positive(value: float, key: str, path: str) -> float:
    if value <= 0:
        raise VesselFileError(f"{path}: {key} must be positive, got {value:g}")
    return value


def _non_negative(value: float, key: str, path: str) -> float:
    """A limit that may be 0: an astern rating of 0 is a thruster that pushes one way only."""
    if value < 0:
        raise VesselFileError(f"{path}: {key} must be 0 or more (0: it pushes one way only), got {value:g}")
    return value


def _matrix(table: dict, key: str, path: str) -> np.ndarray:
    raw = _get(table, key, "model.", path, list)
    try:
        m = np.array(raw, dtype=float)
    except (TypeError, ValueError) as err:
        raise VesselFileError(f"{path}: model.{key} must be a 3x3 array of numbers") from err
    if m.shape != (3, 3) or not np.all(np.isfinite(m)):
        raise VesselFileError(f"{path}: model.{key} must be a 3x3 array of finite numbers, got shape {m.shape}")
    return m


VESSEL_KEYS = {
    "vessel": {"name", "mass_kg", "length_pp_m", "length_overall_m", "beam_m", "draught_m"},
    "model": {"M", "D"},
    "wind": {"air_density_kg_m3", "frontal_area_m2", "lateral_area_m2"},
    "thrusters": {"name", "kind", "x_m", "y_m", "angle_deg", "max_thrust_n", "max_astern_thrust_n", "group"},
}
NEAR_MISS = 0.75  # an unknown key this like a known one (difflib's ratio) is taken for a misspelling of it


def _unknown_keys(doc: dict, path: str) -> list[str]:
    """One warning per key or table this tool does not read (something a later contract adds); a key so like a
    known one that it is most likely that key misspelt is an error naming both, since a misspelt `group` or
    `beam_m` would silently change the verdict or be reported missing."""
    out = []

    def check(where: str, keys, known: set[str]) -> None:
        for k in sorted(set(keys) - known):
            near = difflib.get_close_matches(k, sorted(known), n=1, cutoff=NEAR_MISS)
            if near:
                what = "key" if where else "table"
                raise VesselFileError(f"{path}: unknown {what} {where}{k}: did you mean {where}{near[0]}? (the "
                                      f"{what}s there are {', '.join(sorted(known))})")
            out.append(f"{path}: unknown {'table' if not where else 'key'} {where}{k if where else f'[{k}]'} "
                       "ignored")

    check("", doc, set(VESSEL_KEYS))
    for section in ("vessel", "model", "wind"):
        if isinstance(doc.get(section), dict):
            check(f"{section}.", doc[section], VESSEL_KEYS[section])
    for i, t in enumerate(doc.get("thrusters") or []):
        if isinstance(t, dict):
            check(f"thrusters[{i}].", t, VESSEL_KEYS["thrusters"])
    return out


def parse_vessel(doc: dict, path: str) -> Vessel:
    """Validate a parsed vessel TOML document; `path` only names it in errors."""
    unknown = _unknown_keys(doc, path)  # first: a misspelt key is named as such, not as the key missing
    for section in ("vessel", "model", "wind"):
        if not isinstance(doc.get(section), dict):
            raise VesselFileError(f"{path}: missing table [{section}]")
    v, m, w = doc["vessel"], doc["model"], doc["wind"]
    name = _get(v, "name", "vessel.", path, str)
    dims = {k: _positive(_get(v, k, "vessel.", path), f"vessel.{k}", path)
            for k in ("mass_kg", "length_pp_m", "length_overall_m", "beam_m", "draught_m")}
    M, D = _matrix(m, "M", path), _matrix(m, "D", path)
    if not np.allclose(M, M.T, rtol=1e-6, atol=1e-9 * np.abs(M).max()):
        raise VesselFileError(f"{path}: model.M must be symmetric")
    if np.linalg.eigvalsh(M).min() <= 0:
        raise VesselFileError(f"{path}: model.M must be positive definite (eigenvalues {np.linalg.eigvalsh(M)})")
    if np.linalg.eigvalsh(0.5 * (D + D.T)).min() <= 0:
        raise VesselFileError(f"{path}: model.D must be dissipative (D + D^T positive definite)")
    if M[0, 0] < dims["mass_kg"]:
        raise VesselFileError(f"{path}: model.M[0][0] ({M[0, 0]:g} kg) is below vessel.mass_kg")
    wind = {k: _positive(_get(w, k, "wind.", path), f"wind.{k}", path)
            for k in ("air_density_kg_m3", "frontal_area_m2", "lateral_area_m2")}
    raw = doc.get("thrusters")
    if not isinstance(raw, list) or not raw:
        raise VesselFileError(f"{path}: needs at least one [[thrusters]] table")
    thrusters = []
    for i, t in enumerate(raw):
        where = f"thrusters[{i}]."
        if not isinstance(t, dict):
            raise VesselFileError(f"{path}: {where[:-1]} must be a table")
        kind = _get(t, "kind", where, path, str)
        if kind not in THRUSTER_KINDS:
            raise VesselFileError(f"{path}: {where}kind must be one of {THRUSTER_KINDS}, got {kind!r}")
        group = t.get("group")
        if group is not None and not isinstance(group, str):
            raise VesselFileError(f"{path}: {where}group must be a string, got {group!r}")
        thrusters.append(Thruster(
            name=_get(t, "name", where, path, str), kind=kind,
            x_m=_get(t, "x_m", where, path), y_m=_get(t, "y_m", where, path),
            angle_rad=np.deg2rad(_get(t, "angle_deg", where, path)),
            max_thrust_n=_positive(_get(t, "max_thrust_n", where, path), f"{where}max_thrust_n", path),
            group=group,
            max_astern_thrust_n=None if "max_astern_thrust_n" not in t else _non_negative(
                _get(t, "max_astern_thrust_n", where, path), f"{where}max_astern_thrust_n", path),
        ))
    names = [t.name for t in thrusters]
    if len(set(names)) != len(names):
        raise VesselFileError(f"{path}: thruster names must be unique, got {names}")
    vessel = Vessel(name=name, **dims, M=M, D=D, **wind, thrusters=tuple(thrusters), source=path,
                    warnings=tuple(unknown))
    if np.linalg.matrix_rank(vessel.T) < 3:
        raise VesselFileError(f"{path}: the thrusters cannot produce force in all of surge, sway and yaw")
    return vessel


def load_vessel(path) -> Vessel:
    """Read and validate a vessel TOML file (a path or an importlib Traversable)."""
    doc, _text = read_toml(path, VesselFileError, "vessel file")
    return parse_vessel(doc, str(path))


def vessel_from_text(text: str, name: str) -> Vessel:
    """Parse vessel TOML text (for example an attachment of a log)."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise VesselFileError(f"{name}: not valid TOML: {err}") from err
    return parse_vessel(doc, name)
