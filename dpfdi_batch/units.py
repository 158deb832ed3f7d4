"""The one place where logger units (degrees, knots, percent, WGS-84) turn into SI and back."""

from __future__ import annotations

import numpy as np

KNOT_MPS = 1852.0 / 3600.0
WGS84_A = 6378137.0
WGS84_E2 = 6.69437999014e-3


def knots_to_mps(kn):
    return np.asarray(kn, dtype=float) * KNOT_MPS


def mps_to_knots(v):
    return np.asarray(v, dtype=float) / KNOT_MPS


def wrap(rad):
    """Radians (any range) to (-pi, pi]; an array in one new array (a whole log's heading is wrapped at once)."""
    a = np.pi - np.asarray(rad)
    if not isinstance(a, np.ndarray):
        return np.pi - np.mod(a, 2 * np.pi)
    np.mod(a, 2 * np.pi, out=a)
    return np.subtract(np.pi, a, out=a)


def deg_to_rad_wrapped(deg):
    """Degrees (any range) to radians in (-pi, pi]."""
    return wrap(np.deg2rad(np.asarray(deg, dtype=float)))


def rad_to_deg_360(rad):
    """Radians to degrees in [0, 360)."""
    d = np.mod(np.rad2deg(np.asarray(rad, dtype=float)), 360.0)
    return np.where(d >= 360.0, 0.0, d)


def percent_to_newton(percent, max_thrust_n):
    return np.asarray(percent, dtype=float) / 100.0 * np.asarray(max_thrust_n, dtype=float)


THRUST_UNITS = ("N", "kN", "percent", "percent_rpm", "percent_pitch")


def command_to_newton(value, unit: str, max_thrust_n: float):
    """A thrust command in a logger's unit as force (N): newtons, kilonewtons, percent of the rating, or percent of
    full rpm or pitch, whose thrust goes as n|n| (the propeller law), so 50 % rpm is 25 % of the rating."""
    v = np.asarray(value, dtype=float)
    if unit == "N":
        return v
    if unit == "kN":
        return v * 1e3
    if unit == "percent":
        return percent_to_newton(v, max_thrust_n)
    if unit in ("percent_rpm", "percent_pitch"):
        s = v / 100.0
        return s * np.abs(s) * float(max_thrust_n)
    raise ValueError(f"unknown thrust unit {unit!r}; known: {THRUST_UNITS}")


def _radii(lat0_rad: float) -> tuple[float, float]:
    """Meridional and prime-vertical radii of curvature (m) at latitude lat0."""
    s2 = np.sin(lat0_rad) ** 2
    n = WGS84_A / np.sqrt(1 - WGS84_E2 * s2)
    m = WGS84_A * (1 - WGS84_E2) / (1 - WGS84_E2 * s2) ** 1.5
    return m, n


def geodetic_to_ned(lat_deg, lon_deg, lat0_deg: float, lon0_deg: float):
    """Flat-earth local NED (north, east) in m about (lat0, lon0); accurate to cm over a DP footprint."""
    lat0 = np.deg2rad(lat0_deg)
    m, n = _radii(lat0)
    north = np.deg2rad(np.asarray(lat_deg, dtype=float) - lat0_deg) * m
    east = np.deg2rad(np.asarray(lon_deg, dtype=float) - lon0_deg) * n * np.cos(lat0)
    return north, east


def ned_to_geodetic(north, east, lat0_deg: float, lon0_deg: float):
    """Inverse of `geodetic_to_ned`."""
    lat0 = np.deg2rad(lat0_deg)
    m, n = _radii(lat0)
    lat = lat0_deg + np.rad2deg(np.asarray(north, dtype=float) / m)
    lon = lon0_deg + np.rad2deg(np.asarray(east, dtype=float) / (n * np.cos(lat0)))
    return lat, lon
