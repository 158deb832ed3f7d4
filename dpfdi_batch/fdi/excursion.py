"""Excursions: where the vessel is as far off station as a DP position or heading warning would say.

A confirmed alarm during which the vessel went that far off is an episode however soon it was over: a shorter
alarm must never hide what the DP operator saw on the console.
"""

from __future__ import annotations

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from ..ingest.voyage import Voyage

EXCURSION_M = 3.0  # a DP position warning's usual limit
EXCURSION_DEG = 3.0  # ...and a heading warning's
REFERENCE_S = 600.0  # without a logged setpoint: the station held, the median pose over this long before
BLOCK_S = 10.0  # ...taken over blocks of this length


def _trailing_median(x: np.ndarray, dt: float) -> np.ndarray:
    """(n, k) the median of x over the REFERENCE_S before each sample (the first block's mean before that)."""
    b = max(1, int(round(BLOCK_S / dt)))
    n = len(x)
    nb = -(-n // b)
    padded = np.concatenate([x, np.repeat(x[-1:], nb * b - n, axis=0)])
    blocks = np.nanmean(padded.reshape(nb, b, -1), axis=1)
    w = max(1, int(round(REFERENCE_S / BLOCK_S)))
    head = np.repeat(blocks[:1], w - 1, axis=0)
    med = np.nanmedian(sliding_window_view(np.concatenate([head, blocks]), w, axis=0), axis=-1)  # (nb, k)
    return np.repeat(np.concatenate([blocks[:1], med[:-1]]), b, axis=0)[:n]


def excursion_samples(voyage: Voyage) -> np.ndarray:
    """(n,) True where the measured pose is EXCURSION_M or EXCURSION_DEG off the DP setpoint (where the log has
    one), else off the median pose of the REFERENCE_S before."""
    eta = voyage.eta.copy()
    ok = np.isfinite(eta).all(axis=1)
    if not ok.any():
        return np.zeros(len(eta), dtype=bool)
    idx = np.arange(len(eta))
    eta[:, 2] = np.interp(idx, idx[ok], np.unwrap(eta[ok, 2]))  # bridged over gaps, which `valid` leaves out
    eta[:, :2] = np.stack([np.interp(idx, idx[ok], eta[ok, j]) for j in range(2)], axis=1)
    sp = voyage.setpoint
    if sp is None:
        ref = _trailing_median(eta, voyage.dt)
    else:
        ref = sp.copy()
        ref[:, 2] = eta[:, 2] + np.angle(np.exp(1j * (sp[:, 2] - eta[:, 2])))
    with np.errstate(invalid="ignore"):
        off = (np.hypot(eta[:, 0] - ref[:, 0], eta[:, 1] - ref[:, 1]) >= EXCURSION_M) | (
            np.rad2deg(np.abs(eta[:, 2] - ref[:, 2])) >= EXCURSION_DEG)
    return off & voyage.valid
