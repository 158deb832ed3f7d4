"""Thruster effectiveness against a vessel's baseline: the wind curves of a fixed earlier voyage, so that a thruster
already degraded when a log starts shows, and voyages can be compared (a fleet trends them).

Within one log the wind fit and the bias absorb a steady missing force (benchmarks/health/identifiability.py).
With the wind curves held at the baseline's, what is left is estimated per thruster group by instrumental
variables: the equation error M nu' + D nu - T u - tau_wind is regressed on each group's commanded force, with the
wind load as the instrument. The DP's commands answer the position error, which the unmodelled forces drive, so
ordinary least squares comes out biased low for every group; the wind load moves the commands (the DP holds
against it) and is independent of the waves and the current. Constants per axis and block of `BLOCK_S` take the
current and slow error of the curves out. Each group is estimated in turn with the others delivering their command
(one degraded group at a time, as the paper's isolation assumes one failure): estimated jointly, the groups the
weather hardly excites spread their error into the others (benchmarks/fleet/fouling.py, the tuning months).
Thrusters of one group (a close pair) are commanded alike and share one estimate. The result is relative to the
baseline voyage: 1 there by construction.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import pairwise

import numpy as np

from ..model.dynamics import Model, wind_load
from ..model.signals import smooth
from ..model.windows import Drive
from .detection import EQUATION_SMOOTH_S, equation_error, smoothed_relative_wind

BLOCK_S = 900.0  # the constants (current, slow error of the curves) are free per axis and block of this length
FOLDS = 8  # contiguous parts of the log left out in turn for the jackknife standard error
MIN_USABLE_S = 900.0  # less usable log than this: no estimate
MIN_LOAD = 0.02  # a group commanded less than this share of its rating on average is not estimated
MIN_FIRST_STAGE = 0.01  # share of a group's force variation the wind load must explain for an estimate
BASIS = ("against the vessel's baseline (the wind curves of the voyage named in thruster_health_baseline): each "
         "thruster group's share of its command delivered, the other groups taken as delivering theirs, from the "
         "force balance with the wind load as instrument; 1 on the baseline voyage by construction; thrusters of "
         "one group share one estimate")


@dataclass(frozen=True)
class BaselineHealth:
    """Per thruster group: effectiveness against the baseline and its jackknife standard error (NaN: not
    estimated), the group's members and mean |command| / rating; the usable time it rests on."""

    groups: tuple[str, ...]
    members: tuple[tuple[str, ...], ...]
    effectiveness: np.ndarray  # (G,)
    stderr: np.ndarray  # (G,)
    load: np.ndarray  # (G,)
    usable_s: float
    reason: str = ""  # why nothing was estimated, if so
    wind_speed_mps: float = float("nan")  # the voyage's mean relative wind speed
    wind_angle_rad: float = float("nan")  # and the circular mean of its relative wind angle (0 = head wind)

    def of_thruster(self, name: str) -> tuple[float, float]:
        """(effectiveness, stderr) of the group the thruster belongs to."""
        g = next(i for i, m in enumerate(self.members) if name in m)
        return float(self.effectiveness[g]), float(self.stderr[g])


def group_index(groups: tuple[str, ...]) -> tuple[tuple[str, ...], np.ndarray]:
    """The distinct groups in order of first appearance and a (G, N) 0/1 membership matrix."""
    names = tuple(dict.fromkeys(groups))
    return names, np.array([[float(x == g) for x in groups] for g in names])


def _within(a: np.ndarray, block: np.ndarray, n_blocks: int) -> np.ndarray:
    """`a` (m, ...) less its mean over each block: the per-block constants taken out (Frisch-Waugh)."""
    flat = a.reshape(len(a), -1)
    sums = np.zeros((n_blocks, flat.shape[1]))
    np.add.at(sums, block, flat)
    counts = np.bincount(block, minlength=n_blocks)[:, None]
    return (flat - (sums / np.maximum(counts, 1))[block]).reshape(a.shape)


def instrumented_gains(y: np.ndarray, X: np.ndarray, Z: np.ndarray) -> np.ndarray:
    """Two-stage least squares of y (m,) on X (m, G) with instruments Z (m, K), K >= G."""
    fitted = Z @ np.linalg.lstsq(Z, X, rcond=None)[0]
    return np.linalg.lstsq(fitted, y, rcond=None)[0]


def single_group_gains(ZZ: np.ndarray, ZX: np.ndarray, Zy: np.ndarray, XX: np.ndarray) -> np.ndarray:
    """Two-stage least squares of y on each column of X alone (G,), from the moments Z'Z (K, K), Z'X (K, G), Z'y
    (K,) and each column's x'x (G,): b_g = x_g' P y / x_g' P x_g with P the projection on the instruments; NaN
    where the instruments explain less than MIN_FIRST_STAGE of the column (the wind hardly moved that group)."""
    W = np.linalg.lstsq(ZZ, np.column_stack([ZX, Zy]), rcond=None)[0]  # (Z'Z)^-1 [Z'X, Z'y]
    Pxy = ZX.T @ W[:, -1]
    Pxx = np.einsum("kg,kg->g", ZX, W[:, :-1])
    weak = ~(Pxx > MIN_FIRST_STAGE * XX)
    return np.where(weak, np.nan, Pxy / np.where(weak, 1.0, Pxx))


def baseline_health(model: Model, drive: Drive, usable: np.ndarray, vessel) -> BaselineHealth:
    """Each group's effectiveness with the model's wind curves (the baseline's) held fixed; see the module."""
    names, member = group_index(tuple(vessel.groups))
    members = tuple(tuple(np.flatnonzero(row)) for row in member)
    named = tuple(tuple(vessel.names[i] for i in m) for m in members)
    max_thrust_n = np.asarray(vessel.max_thrust_n, dtype=float)
    dt, n = drive.dt, len(usable)
    speed, gamma = smoothed_relative_wind(drive)
    tau_w = wind_load(model.wind_scale, model.wind_curve, speed, gamma)
    err = equation_error(model, drive, tau_w)
    forces = np.stack([drive.force(m) for m in member], axis=2)  # (n, 3, G)
    forces = smooth(forces.reshape(n, -1), dt, EQUATION_SMOOTH_S).reshape(forces.shape)  # as its velocities
    ok = usable & np.all(np.isfinite(err), axis=1) & np.all(np.isfinite(tau_w), axis=1)
    weather = {"wind_speed_mps": float(np.mean(speed[ok])) if ok.any() else np.nan,
               "wind_angle_rad": float(np.angle(np.mean(np.exp(1j * gamma[ok])))) if ok.any() else np.nan}
    load = np.array([np.nanmean(np.abs(drive.thrust[ok][:, list(m)])) / np.mean(max_thrust_n[list(m)])
                     if ok.any() else 0.0 for m in members])
    G = len(names)
    nan = np.full(G, np.nan)
    usable_s = float(ok.sum() * dt)
    if usable_s < MIN_USABLE_S:
        return BaselineHealth(names, named, nan, nan, load, usable_s,
                              f"{usable_s:.0f} s of usable log, at least {MIN_USABLE_S:.0f} s needed", **weather)
    idx = np.flatnonzero(ok)
    block = (idx * dt // BLOCK_S).astype(int)
    block = np.unique(block, return_inverse=True)[1]
    n_blocks = int(block.max()) + 1
    scale = np.std(err[idx], axis=0)
    scale = np.where(scale > 0, scale, 1.0)
    y = _within(err[idx] / scale, block, n_blocks)  # (m, 3)
    X = _within(forces[idx] / scale[None, :, None], block, n_blocks)  # (m, 3, G)
    Z = np.zeros((len(idx), 3, 9))
    for a in range(3):  # every component of the wind load instruments every axis
        Z[:, a, 3 * a:3 * a + 3] = tau_w[idx] / scale[a]
    Z = _within(Z, block, n_blocks)
    fit = np.flatnonzero(load >= MIN_LOAD)
    if not len(fit):
        return BaselineHealth(names, named, nan, nan, load, usable_s, "no thruster group carried load", **weather)
    folds = list(pairwise(np.linspace(0, len(idx), FOLDS + 1).astype(int)))  # contiguous parts of the log
    # moments per fold, summed over the three axes: enough for the estimate on any union of folds
    A = np.array([np.einsum("mak,mal->kl", Z[a:b], Z[a:b]) for a, b in folds])
    B = np.array([np.einsum("mak,mag->kg", Z[a:b], X[a:b]) for a, b in folds])
    c = np.array([np.einsum("mak,ma->k", Z[a:b], y[a:b]) for a, b in folds])
    XX = np.array([np.einsum("mag,mag->g", X[a:b], X[a:b]) for a, b in folds])
    est = single_group_gains(A.sum(0), B.sum(0), c.sum(0), XX.sum(0))
    leave_out = np.array([single_group_gains(A.sum(0) - A[f], B.sum(0) - B[f], c.sum(0) - c[f], XX.sum(0) - XX[f])
                          for f in range(FOLDS)])
    stderr = np.sqrt((FOLDS - 1) / FOLDS * ((leave_out - leave_out.mean(axis=0)) ** 2).sum(axis=0))
    eff, se = nan.copy(), nan.copy()
    eff[fit], se[fit] = 1.0 + est[fit], stderr[fit]
    return BaselineHealth(names, named, eff, se, load, usable_s, **weather)
