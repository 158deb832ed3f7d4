"""Sliding windows over a voyage, all integrated as one batch (paper eq. 5-6, 8).

A window starts at sample `s`, lasts `S` samples, is initialised from the measured state at `s` and driven
by the commanded thrust (scaled per failure mode) and the measured wind.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .dynamics import Model, simulate
from .residual import RESIDUALS
from .vessel import thrust_force, thrust_forces_each

MAX_BATCH_ELEMENTS = 500_000  # trajectories x steps integrated at once; bounds memory (about 200 bytes each)


@dataclass(frozen=True)
class Drive:
    """Per-sample inputs of the model over a whole voyage, SI: states to start from, thrust, wind, bias."""

    x0: np.ndarray  # (n, 6) state each window may start from
    meas: np.ndarray  # (n, 3) measured pose the prediction is compared with
    thrust: np.ndarray  # (n, N) commanded thrust
    wind_ne: np.ndarray  # (n, 2)
    T: np.ndarray  # (3, N)
    dt: float
    columns: np.ndarray | None = None  # (n, 3, N) per-sample configuration where azimuth angles were logged
    drift: np.ndarray | None = None  # (n, 3) body force of a slow wave drift learnt from the log (model.wavedrift)

    def force(self, effectiveness: np.ndarray | None = None) -> np.ndarray:
        """Body force of the commands per sample (n, 3), each thruster's scaled by `effectiveness` (N,)."""
        return thrust_force(self.thrust, self.T, self.columns, effectiveness)

    def forces_each(self) -> np.ndarray:
        """Each thruster's body force of its commands alone, per sample (N, n, 3)."""
        return thrust_forces_each(self.thrust, self.T, self.columns)

    def thruster_forces(self) -> ThrusterForces:
        """`forces_each` as a sequence that makes each thruster's (n, 3) when asked, holding none."""
        return ThrusterForces(self.thrust, self.T, self.columns)


@dataclass(frozen=True)
class ThrusterForces:
    """Each thruster's body force of its commands alone, (n, 3) for `forces[j]`, made when asked: what
    `Drive.forces_each` holds at once (N, n, 3), for a long log's sequential test one thruster at a time."""

    thrust: np.ndarray  # (n, N)
    T: np.ndarray  # (3, N)
    columns: np.ndarray | None = None  # (n, 3, N)

    def __len__(self) -> int:
        return self.thrust.shape[1]

    def __getitem__(self, j: int) -> np.ndarray:
        if not 0 <= j < len(self):
            raise IndexError(j)
        column = self.T[:, j] if self.columns is None else self.columns[:, :, j]
        return self.thrust[:, j, None] * column


@dataclass(frozen=True)
class Mapped:
    """`items[j]` through `fn`, each made when asked (a low-pass of each thruster's force, one at a time)."""

    items: Sequence[np.ndarray]
    fn: Callable[[np.ndarray], np.ndarray]

    def __len__(self) -> int:
        return len(self.items)

    def __getitem__(self, j: int) -> np.ndarray:
        return self.fn(self.items[j])


def valid_starts(valid: np.ndarray, length: int, step: int, lo: int = 0, hi: int | None = None) -> np.ndarray:
    """Start indices s in [lo, hi) on a `step` grid whose whole window [s, s + length) is valid."""
    hi = len(valid) - length + 1 if hi is None else min(hi, len(valid) - length + 1)
    starts = np.arange(lo, max(lo, hi), step)
    bad = np.concatenate([[0], np.cumsum(~valid)])
    ok = (bad[starts + length] - bad[starts]) == 0
    return starts[ok]


def gather(a: np.ndarray, starts: np.ndarray, length: int) -> np.ndarray:
    """Stack the windows of `a` (n, ...) into (B, length, ...)."""
    return a[starts[:, None] + np.arange(length)]


def window_batches(n_windows: int, length: int, modes: int = 1) -> list[slice]:
    """Slices of at most MAX_BATCH_ELEMENTS // (modes x length) windows: the batches `predict` integrates at once."""
    per = max(1, MAX_BATCH_ELEMENTS // max(1, modes * length))
    return [slice(lo, lo + per) for lo in range(0, n_windows, per)]


def predict(model: Model, drive: Drive, starts: np.ndarray, length: int, effectiveness: np.ndarray,
            bias: np.ndarray | None = None) -> np.ndarray:
    """Predicted poses (B, M, S, 3) for B windows under M failure modes; `effectiveness` (M, N) scales each
    thruster's command; `bias` (B, 3), or (B, M, 3) one per mode, is a body-frame force held over each window."""
    B, M, S = len(starts), len(effectiveness), length
    out = np.empty((B, M, S, 3))
    for batch in window_batches(B, S, M):  # batches of windows, only to bound memory
        st = starts[batch]
        b = len(st)
        u = gather(drive.thrust, st, S)  # (b, S, N)
        if drive.columns is None:
            tau = np.einsum("bsn,mn,kn->bmsk", u, effectiveness, drive.T)
        else:  # azimuths at their logged angles: the configuration of each sample
            tau = np.einsum("bsn,mn,bskn->bmsk", u, effectiveness, gather(drive.columns, st, S))
        if bias is not None:
            b_ = bias[batch]
            tau = tau + (b_[:, :, None, :] if b_.ndim == 3 else b_[:, None, None, :])
        if drive.drift is not None:
            tau = tau + gather(drive.drift, st, S)[:, None]
        wind = np.broadcast_to(gather(drive.wind_ne, st, S)[:, None], (b, M, S, 2))
        x0 = np.broadcast_to(drive.x0[st][:, None], (b, M, 6))
        traj = simulate(x0.reshape(b * M, 6), tau.reshape(b * M, S, 3), wind.reshape(b * M, S, 2), drive.dt,
                        model)
        out[batch] = traj[..., :3].reshape(b, M, S, 3)
    return out


def mode_residuals(model: Model, drive: Drive, starts: np.ndarray, length: int, effectiveness: np.ndarray,
                   bias: np.ndarray | None, residual: str, length_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Predicted poses (B, M, S, 3) of every window under every failure mode, and their residual (B, M, S)
    against the measured pose (`residual` names one of residual.RESIDUALS)."""
    pred = predict(model, drive, starts, length, effectiveness, bias)
    return pred, RESIDUALS[residual](pred, gather(drive.meas, starts, length)[:, None], length_m)


def mode_signatures(pred: np.ndarray, residual: str, length_m: float) -> np.ndarray:
    """Residual (B, M - 1, S) between each failure mode's prediction and the first mode's (the reference), from
    `predict`'s (B, M, S, 3): what the failure alone adds to a window, whatever the measurement."""
    return RESIDUALS[residual](pred[:, 1:], pred[:, :1], length_m)
