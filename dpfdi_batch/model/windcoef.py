"""Wind coefficient curves C_X, C_Y, C_N of the relative wind angle gamma (rad, 0 = head wind).

Two forms: Blendermann's parametric curves (the simulator's truth and the fit's prior) and a short
Fourier series (cosine terms for C_X, sine terms for C_Y and C_N) that the voyage fit identifies.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Blendermann:
    """Blendermann (1994) curves as given in Fossen (2011) section 8.1; default row: offshore supply vessel."""

    cdt: float = 0.90
    cdl_af_bow: float = 0.55
    cdl_af_stern: float = 0.80
    delta: float = 0.55
    sl_over_loa: float = 0.05
    frontal_area_m2: float = 300.0
    lateral_area_m2: float = 900.0

    def __call__(self, gamma: np.ndarray) -> np.ndarray:
        """Coefficients [C_X, C_Y, C_N] stacked on a last axis of size 3 (dimensionless)."""
        g = np.angle(np.exp(1j * np.asarray(gamma, dtype=float)))
        a = np.abs(g)
        sign = np.where(g < 0, -1.0, 1.0)
        cdl_af = np.where(a < np.pi / 2, self.cdl_af_bow, self.cdl_af_stern)
        cdl = cdl_af * self.frontal_area_m2 / self.lateral_area_m2
        den = 1.0 - 0.5 * self.delta * (1.0 - cdl / self.cdt) * np.sin(2 * a) ** 2
        cx = -cdl_af * np.cos(a) / den
        cy = self.cdt * np.sin(a) / den
        cn = (self.sl_over_loa - 0.18 * (a - np.pi / 2)) * cy
        return np.stack([cx, sign * cy, sign * cn], axis=-1)


def fourier_basis(gamma: np.ndarray, order: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Basis columns for C_X (1, cos k g), C_Y and C_N (sin k g), k = 1..order; shapes (..., n_dof)."""
    g = np.asarray(gamma, dtype=float)[..., None]
    k = np.arange(1, order + 1)
    cos = np.concatenate([np.ones_like(g), np.cos(k * g)], axis=-1)
    sin = np.sin(k * g)
    return cos, sin, sin


@dataclass(frozen=True)
class FourierWind:
    """C_X = a0 + sum a_k cos(k g), C_Y = sum b_k sin(k g), C_N = sum c_k sin(k g).

    `theta` holds [a_0..a_K, b_1..b_K, c_1..c_K]; `order` is K.
    """

    order: int
    theta: tuple[float, ...]

    @property
    def slices(self) -> tuple[slice, slice, slice]:
        k = self.order
        return slice(0, k + 1), slice(k + 1, 2 * k + 1), slice(2 * k + 1, 3 * k + 1)

    def __call__(self, gamma: np.ndarray) -> np.ndarray:
        """(..., 3) coefficients at `gamma`. cos(k g) and sin(k g) by the angle-addition recurrence: two
        trigonometric calls per angle instead of 2K (the model evaluates this at every step of every window)."""
        g = np.asarray(gamma, dtype=float)
        th = self.theta
        a, b, c = (th[s] for s in self.slices)
        c1, s1 = np.cos(g), np.sin(g)
        out = np.zeros((*g.shape, 3))
        out[..., 0] = a[0]
        ck, sk = c1, s1
        for k in range(self.order):
            out[..., 0] += a[k + 1] * ck
            out[..., 1] += b[k] * sk
            out[..., 2] += c[k] * sk
            ck, sk = ck * c1 - sk * s1, sk * c1 + ck * s1
        return out

    @staticmethod
    def n_params(order: int) -> int:
        return 3 * order + 1

    @classmethod
    def project(cls, curve, order: int) -> FourierWind:
        """Least-squares projection of any curve onto the Fourier form (used for the prior)."""
        g = np.linspace(-np.pi, np.pi, 721)
        c = curve(g)
        bases = fourier_basis(g, order)
        theta = np.concatenate([np.linalg.lstsq(b, c[:, j], rcond=None)[0] for j, b in enumerate(bases)])
        return cls(order, tuple(float(t) for t in theta))


@dataclass(frozen=True)
class NoWind:
    """No wind model at all: the ablation baseline."""

    def __call__(self, gamma: np.ndarray) -> np.ndarray:
        return np.zeros((*np.shape(gamma), 3))


@dataclass(frozen=True)
class TabulatedWind:
    """Any curve as a table on a uniform grid of `len(values)` angles from -pi, interpolated periodically: how a
    saved fit keeps its prior (which may itself be an earlier fit) without nesting."""

    values: tuple[tuple[float, float, float], ...]

    @classmethod
    def of(cls, curve, n: int = 360) -> TabulatedWind:
        g = -np.pi + 2 * np.pi * np.arange(n) / n
        return cls(tuple(tuple(float(v) for v in row) for row in curve(g)))

    def __call__(self, gamma: np.ndarray) -> np.ndarray:
        table = np.asarray(self.values)
        n = len(table)
        x = (np.angle(np.exp(1j * np.asarray(gamma, dtype=float))) + np.pi) * n / (2 * np.pi)
        i = np.floor(x).astype(int) % n
        f = (x - np.floor(x))[..., None]
        return (1.0 - f) * table[i] + f * table[(i + 1) % n]
