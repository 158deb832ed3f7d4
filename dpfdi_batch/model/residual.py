"""Residuals between predicted and measured pose, selected by name.

`paper`: r = sqrt(ex^2 + ey^2) exp(e_psi) (paper eq. 5), which shrinks for negative heading errors.
`bow_metres`: r = sqrt(ex^2 + ey^2) + (L_pp / 2) |e_psi|, the horizontal error in metres at the bow,
symmetric in the sign of the heading error.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .dynamics import wrap

Residual = Callable[[np.ndarray, np.ndarray, float], np.ndarray]


def paper_residual(pred: np.ndarray, meas: np.ndarray, length_m: float) -> np.ndarray:
    e = pred - meas
    return np.hypot(e[..., 0], e[..., 1]) * np.exp(wrap(e[..., 2]))


def bow_metres_residual(pred: np.ndarray, meas: np.ndarray, length_m: float) -> np.ndarray:
    e = pred - meas
    return np.hypot(e[..., 0], e[..., 1]) + 0.5 * length_m * np.abs(wrap(e[..., 2]))


RESIDUALS: dict[str, Residual] = {"paper": paper_residual, "bow_metres": bow_metres_residual}
