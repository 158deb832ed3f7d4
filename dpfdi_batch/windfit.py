"""Identification of the wind coefficient curves from a fault-free span of a voyage (paper section III-B).

Equation error: tau_w = M nu' + D nu - T u (- b), with nu' from smoothed differentiation, both sides
averaged over a short interval so that thruster lag and sensor noise average out. The Fourier
coefficients get a Gaussian prior centred on the Blendermann curve of the vessel type, so that what the
data cannot tell (angles the voyage never saw) stays at the prior, and the posterior covariance gives the
standard errors. Optionally a body-frame bias force per segment (current, mean wave drift) is estimated
jointly so that it is not absorbed into the wind curves.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .model import relative_wind, wrap
from .signals import moving_average, smooth
from .vessel import Vessel
from .windcoef import Blendermann, FourierWind, fourier_basis


@dataclass(frozen=True)
class WindFitConfig:
    """Settings of the fit; angles in rad, times in s."""

    order: int = 5
    prior_std: float = 0.15
    bias: bool = True
    bias_segment_s: float = 3600.0
    bias_prior_std_n: tuple[float, float, float] = (3e5, 3e5, 1e7)
    average_s: float = 20.0
    smooth_s: float = 20.0
    blend_deg: float = 15.0
    min_span_s: float = 300.0
    min_coverage_deg: float = 30.0
    good_position_rms_m: float = 5.0  # a fit is worth reusing when its validation error is within these
    good_heading_rms_deg: float = 3.0


BLENDERMANN_PRIOR = "Blendermann offshore supply vessel (table row)"


@dataclass(frozen=True)
class WindPrior:
    """The curves the fit starts from and falls back to outside the covered range, and where they came from."""

    curve: object  # any curve: gamma (rad) -> [C_X, C_Y, C_N]
    source: str


@dataclass(frozen=True)
class CoveredCurve:
    """The fitted curve inside the covered angle range, blending to the prior outside it."""

    fitted: FourierWind
    prior: object  # any curve: the Blendermann row in Fourier form, or an earlier fit as a table
    center_rad: float
    half_width_rad: float
    blend_rad: float

    def weight(self, gamma: np.ndarray) -> np.ndarray:
        """1 inside the covered range, falling linearly to 0 over `blend_rad` outside it."""
        d = np.abs(wrap(np.asarray(gamma) - self.center_rad)) - self.half_width_rad
        return np.clip(1.0 - d / self.blend_rad, 0.0, 1.0)

    def __call__(self, gamma: np.ndarray) -> np.ndarray:
        w = self.weight(gamma)[..., None]
        return w * self.fitted(gamma) + (1.0 - w) * self.prior(gamma)


@dataclass(frozen=True)
class WindFit:
    """Result of the fit; learned quantities follow scikit-learn's trailing underscore."""

    curve_: CoveredCurve
    theta_std_: tuple[float, ...]
    covariance_: np.ndarray = field(repr=False)
    gamma_range_deg_: tuple[float, float]
    span_s_: tuple[float, float]
    bias_n_: np.ndarray = field(repr=False)
    residual_rms_n_: tuple[float, float, float]
    flags_: tuple[str, ...]
    n_samples_: int
    prior_source_: str = BLENDERMANN_PRIOR

    @property
    def trusted(self) -> bool:
        return not self.flags_

    def coefficient_std(self, gamma: np.ndarray) -> np.ndarray:
        """Standard error of C_X, C_Y, C_N at each angle (prior uncertainty outside the covered range)."""
        order = self.curve_.fitted.order
        bases = fourier_basis(np.asarray(gamma), order)
        k = FourierWind.n_params(order)
        cov = self.covariance_[:k, :k]
        out = []
        for basis, sl in zip(bases, self.curve_.fitted.slices, strict=True):
            c = cov[sl, sl]
            out.append(np.sqrt(np.einsum("...i,ij,...j->...", basis, c, basis)))
        return np.stack(out, axis=-1)


def _ar1_inflation(res: np.ndarray) -> float:
    if len(res) < 3 or not np.any(res):
        return 1.0
    rho = float(np.clip(np.corrcoef(res[:-1], res[1:])[0, 1], 0.0, 0.95))
    return (1.0 + rho) / (1.0 - rho)


def prior_curve(vessel: Vessel, order: int) -> FourierWind:
    """The Blendermann offshore-supply-vessel curve for this vessel's areas, in Fourier form."""
    b = Blendermann(frontal_area_m2=vessel.frontal_area_m2, lateral_area_m2=vessel.lateral_area_m2)
    return FourierWind.project(b, order)


def covered_range(gamma: np.ndarray) -> tuple[float, float]:
    """Circular centre and half-width (rad) of the angles seen (2nd and 98th percentiles about the mean)."""
    c = np.angle(np.mean(np.exp(1j * gamma)))
    d = wrap(gamma - c)
    lo, hi = np.percentile(d, [2, 98])
    return float(wrap(c + 0.5 * (lo + hi))), float(0.5 * (hi - lo))


def fit_wind(vessel: Vessel, t: np.ndarray, eta: np.ndarray, nu: np.ndarray, thrust: np.ndarray,
             wind_ne: np.ndarray, valid: np.ndarray, config: WindFitConfig = WindFitConfig(),
             prior: WindPrior | None = None) -> WindFit:
    """Fit on the given samples (already restricted to the fit span by the caller); SI arrays on one grid.
    `prior` replaces the Blendermann prior, e.g. with the vessel's last good fit."""
    dt = float(t[1] - t[0])
    nu_s = smooth(nu, dt, config.smooth_s)
    nu_dot = smooth(nu, dt, config.smooth_s, deriv=1)
    tau_w = nu_dot @ vessel.M.T + nu_s @ vessel.D.T - thrust @ vessel.T.T
    speed, gamma = relative_wind(eta[:, 2], nu_s[:, 0], nu_s[:, 1], wind_ne[:, 0], wind_ne[:, 1])
    k = FourierWind.n_params(config.order)
    bases = fourier_basis(gamma, config.order)
    q = speed[:, None] ** 2 * vessel.wind_scale  # (n, 3)
    use = valid & np.all(np.isfinite(tau_w), axis=1) & np.isfinite(gamma)
    tau_w, q = np.where(use[:, None], tau_w, 0.0), np.where(use[:, None], q, 0.0)
    bases = tuple(np.where(use[:, None], np.nan_to_num(b), 0.0) for b in bases)
    n_avg = max(1, int(round(config.average_s / dt)))
    seg = np.floor((t - t[0]) / config.bias_segment_s).astype(int) if config.bias else np.zeros(len(t), int)
    n_seg = int(seg.max()) + 1 if config.bias else 0
    rows, ys, dofs = [], [], []
    slices = FourierWind(config.order, (0.0,) * k).slices
    ok_avg = moving_average(use.astype(float), n_avg) > 0.999
    keep = np.flatnonzero(ok_avg)[:: max(1, n_avg // 2)]
    for j in range(3):
        X = np.zeros((len(t), k + 3 * n_seg))
        X[:, slices[j]] = q[:, j:j + 1] * bases[j]
        if config.bias:
            X[np.arange(len(t)), k + 3 * seg + j] = 1.0
        X = moving_average(X, n_avg)[keep]
        y = moving_average(tau_w[:, j], n_avg)[keep]
        rows.append(X)
        ys.append(y)
        dofs.append(np.full(len(y), j))
    X, y, dof = np.concatenate(rows), np.concatenate(ys), np.concatenate(dofs)
    prior = WindPrior(prior_curve(vessel, config.order), BLENDERMANN_PRIOR) if prior is None else prior
    prior_source, prior = prior.source, prior.curve
    prior_theta = prior.theta if isinstance(prior, FourierWind) and prior.order == config.order else \
        FourierWind.project(prior, config.order).theta
    mean0 = np.concatenate([np.asarray(prior_theta), np.zeros(3 * n_seg)])
    prior_var = np.concatenate([np.full(k, config.prior_std**2),
                                np.tile(np.asarray(config.bias_prior_std_n) ** 2, n_seg)])
    sigma = np.array([np.std(y[dof == j]) + 1.0 for j in range(3)])
    for _ in range(2):  # estimate the noise level of each DOF, then refit with it
        w = 1.0 / sigma[dof] ** 2
        A = (X.T * w) @ X + np.diag(1.0 / prior_var)
        b = (X.T * w) @ y + mean0 / prior_var
        theta = np.linalg.solve(A, b)
        res = y - X @ theta
        sigma = np.array([np.sqrt(np.mean(res[dof == j] ** 2)) + 1.0 for j in range(3)])
    cov = np.linalg.inv(A)
    # The residuals are correlated (wave drift, gusts): inflate the covariance by the AR(1) variance factor
    # (1 + rho) / (1 - rho) of the most correlated DOF, so the standard errors are not overconfident.
    cov *= max(_ar1_inflation(res[dof == j]) for j in range(3))
    fitted = FourierWind(config.order, tuple(float(v) for v in theta[:k]))
    ok = valid & np.isfinite(gamma)
    centre, half = covered_range(gamma[ok])
    curve = CoveredCurve(fitted, prior, centre, half, np.deg2rad(config.blend_deg))
    flags = []
    span = float(t[ok][-1] - t[ok][0]) if ok.any() else 0.0
    if span < config.min_span_s:
        flags.append(f"fit span only {span:.0f} s (< {config.min_span_s:.0f} s)")
    if np.rad2deg(2 * half) < config.min_coverage_deg:
        flags.append(f"relative wind angle covered only {np.rad2deg(2 * half):.0f} deg; "
                     "curves outside it are the prior")
    lo, hi = np.rad2deg(centre - half), np.rad2deg(centre + half)
    return WindFit(curve, tuple(float(s) for s in np.sqrt(np.diag(cov))[:k]), cov, (float(lo), float(hi)),
                   (float(t[0]), float(t[-1])), theta[k:].reshape(-1, 3) if n_seg else np.zeros((0, 3)),
                   tuple(float(s) for s in sigma), tuple(flags), len(y), prior_source)
