"""What the thrusters can hold: the set of body forces (X, Y, N) they can produce together, and the largest multiple of
an environmental load that set can counter (the station-keeping reserve; 1 = just enough).

The set is the Minkowski sum of each thruster's own: a fixed-direction thruster (tunnel, main) pushes along its
column of T from -astern rating to +rating; an azimuth anywhere inside its disc of rating (a polygon inscribed in
it, as a capability analysis lets the allocation turn it), or, where it is said not to turn, along its own
direction. Built once as a convex polytope {tau : a_k . tau <= b_k}, the reserve of any number of loads is then a
closed form, vectorised over them: max lambda with -lambda load in the set is min over the faces the load's opposite
points through of b_k / (a_k . (-load)). This is the linear programme of a DP capability analysis (maximise lambda
subject to T f = -lambda load and each thruster within its limits), solved by its polytope instead of once per
sample. Thrust limits only: no forbidden zones, no thruster-hull interaction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from .vessel import Thruster, Vessel

AZIMUTH_SIDES = 36  # polygon inscribed in an azimuth's disc: cos(pi / 36) = 0.996 of the disc's reach
RESERVE_CAP = 10.0  # reported at most: a load under a tenth of what she can hold is "10 or more"
MAX_BATCH_ELEMENTS = 4_000_000  # loads x faces evaluated at once; bounds memory


class CapabilityError(ValueError):
    """The thrusters left cannot push in every direction of surge, sway and yaw (no polytope around zero)."""


@dataclass(frozen=True)
class Capability:
    """The attainable body forces of a set of thrusters: faces a (K, 3) and offsets b (K,) in scaled units (the yaw
    moment divided by `arm_m`, so the three axes are alike for the hull's geometry)."""

    a: np.ndarray
    b: np.ndarray
    arm_m: float
    label: str

    def _scaled(self, tau: np.ndarray) -> np.ndarray:
        return np.asarray(tau, dtype=float) * np.array([1.0, 1.0, 1.0 / self.arm_m])

    def reserve(self, load: np.ndarray) -> np.ndarray:
        """(n,) the largest multiple of each environmental load (n, 3; N, N, N m, what acts on the hull) the thrusters
        can counter, capped at RESERVE_CAP; NaN where the load is not finite."""
        need = -self._scaled(load)  # what the thrusters must produce
        out = np.full(len(need), np.nan)
        per = max(1, MAX_BATCH_ELEMENTS // max(1, len(self.b)))
        for lo in range(0, len(need), per):  # batches only to bound memory
            d = need[lo: lo + per]
            proj = d @ self.a.T  # (b, K)
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = np.where(proj > 1e-12 * np.abs(d).sum(axis=1, keepdims=True), self.b / proj, np.inf)
            out[lo: lo + per] = np.minimum(ratio.min(axis=1), RESERVE_CAP)
        out[~np.isfinite(need).all(axis=1)] = np.nan
        return out

    def largest_scale(self, base: np.ndarray, unit: np.ndarray) -> np.ndarray:
        """(m,) the largest s >= 0 with base + s * unit[j] counterable (base (3,), unit (m, 3), N, N, N m): 0 where
        not even `base` is (the vessel could not hold the base load alone)."""
        b_need, u_need = -self._scaled(base), -self._scaled(unit)
        slack = self.b - self.a @ b_need  # (K,) room left by the base load on each face
        if (slack < -1e-9 * np.abs(self.b).max()).any():
            return np.zeros(len(u_need))
        proj = u_need @ self.a.T  # (m, K)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(proj > 1e-12, np.maximum(slack, 0.0) / proj, np.inf)
        return ratio.min(axis=1)


def _generator(t: Thruster, share: float, sides: int, turns: bool) -> np.ndarray:
    """The body forces (k, 3) whose hull is what thruster `t` can produce at `share` of its rating (an azimuth
    that `turns` anywhere in its disc, else along its vessel-file direction)."""
    if t.kind == "azimuth" and turns:
        phi = 2 * np.pi * np.arange(sides) / sides
        fx, fy = share * t.max_thrust_n * np.cos(phi), share * t.max_thrust_n * np.sin(phi)
        return np.column_stack([fx, fy, t.x_m * fy - t.y_m * fx])
    return np.outer([share * t.max_thrust_n, -share * t.astern_n], t.column)


def _minkowski_hull(generators: list[np.ndarray]) -> np.ndarray:
    """Vertices of the Minkowski sum of the generators' hulls, pruned to hull vertices as it grows."""
    pts = np.zeros((1, 3))
    for g in generators:
        pts = (pts[:, None, :] + g[None, :, :]).reshape(-1, 3)
        if len(pts) > 64:
            try:
                pts = pts[ConvexHull(pts).vertices]
            except QhullError:  # still flat (thrusters so far all in one plane): keep every point
                pts = np.unique(np.round(pts, 6), axis=0)
    return pts


def capability(vessel: Vessel, effectiveness: np.ndarray | None = None, label: str = "intact",
               sides: int = AZIMUTH_SIDES, turning: np.ndarray | None = None) -> Capability:
    """The attainable set of `vessel`'s thrusters, each at `effectiveness` (N,) of its rating (1 each by default;
    0 is a thruster lost); `turning` (N,) says which azimuths turn (default: all; one that does not pushes along
    its vessel-file direction). Raises CapabilityError when the thrusters left cannot push every way."""
    n = len(vessel.thrusters)
    share = np.ones(n) if effectiveness is None else np.clip(np.asarray(effectiveness), 0, 1)
    turns = np.ones(n, dtype=bool) if turning is None else np.asarray(turning, dtype=bool)
    arm = max(vessel.length_overall_m / 2.0, 1.0)
    gens = [_generator(t, s, sides, tn) * np.array([1.0, 1.0, 1.0 / arm])
            for t, s, tn in zip(vessel.thrusters, share, turns, strict=True) if s > 0]
    if not gens:
        raise CapabilityError(f"{label}: no thruster left")
    pts = _minkowski_hull(gens)
    try:
        hull = ConvexHull(pts)
    except QhullError as err:
        raise CapabilityError(f"{label}: the thrusters left cannot produce force in all of surge, sway and yaw") \
            from err
    a, b = hull.equations[:, :3], -hull.equations[:, 3]
    if (b < -1e-9 * np.abs(b).max()).any():
        raise CapabilityError(f"{label}: zero thrust lies outside what the thrusters can produce")
    return Capability(a, np.maximum(b, 0.0), arm, label)


def single_failures(vessel: Vessel, sides: int = AZIMUTH_SIDES,
                    turning: np.ndarray | None = None) -> dict[str, Capability | None]:
    """Each thruster lost in turn: its name -> the others' attainable set (None where they cannot push every way,
    a loss the vessel cannot hold station after in some direction whatever the load)."""
    out: dict[str, Capability | None] = {}
    for i, name in enumerate(vessel.names):
        share = np.ones(len(vessel.thrusters))
        share[i] = 0.0
        try:
            out[name] = capability(vessel, share, f"{name} lost", sides, turning)
        except CapabilityError:
            out[name] = None
    return out


def worst_single_failure(load: np.ndarray, failures: dict[str, Capability | None]) -> tuple[np.ndarray, np.ndarray]:
    """(n,) the reserve with the worst single thruster lost at each load, and (n,) the index of that thruster (a
    loss that leaves no polytope counts as reserve 0)."""
    each = np.stack([np.zeros(len(load)) if c is None else c.reserve(load) for c in failures.values()])
    filled = np.where(np.isnan(each), np.inf, each)
    worst = filled.argmin(axis=0)
    return np.where(np.isfinite(filled.min(axis=0)), filled.min(axis=0), np.nan), worst
