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

from .dynamics import relative_wind, wrap
from .signals import moving_average, smooth
from .vessel import Vessel, thrust_force
from .windcoef import Blendermann, FourierWind, fourier_basis


@dataclass(frozen=True)
class WindFitConfig:
    """Settings of the fit; angles in rad, times in s."""

    order: int = 5
    form: str = "fourier"  # one of WIND_FORMS: fourier (linear, local) | blendermann (parametric, 5 parameters)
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
WIND_FORMS = ("fourier", "blendermann")


def form_phrase(form: str, order: int) -> str:
    """The fitted curves' form as a reader is told it ("Blendermann's form", not the Fourier series it is stored
    in for the model)."""
    if form == "blendermann":
        return f"Blendermann's form (5 parameters, held as a Fourier series of order {order})"
    return f"a Fourier series of order {order}"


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
    form_: str = "fourier"  # the form fitted; the curve is always held in Fourier form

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


def ar1_inflation(res: np.ndarray) -> float:
    """Variance factor (1 + rho) / (1 - rho) of AR(1)-correlated residuals, so standard errors are not
    overconfident."""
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


BLENDERMANN_PARAMS = ("cdt", "cdl_af_bow", "cdl_af_stern", "delta", "sl_over_loa")
BLENDERMANN_PRIOR_STD = (0.18, 0.11, 0.16, 0.15, 0.05)  # about 20 % of the offshore-supply row
BLENDERMANN_BOUNDS = ((0.3, 1.5), (0.1, 1.2), (0.1, 1.5), (0.0, 1.0), (-0.2, 0.3))


def _blendermann(vessel: Vessel, p) -> Blendermann:
    return Blendermann(*(float(v) for v in p), frontal_area_m2=vessel.frontal_area_m2,
                       lateral_area_m2=vessel.lateral_area_m2)


def _blendermann_jacobian(vessel: Vessel, p: np.ndarray, gamma: np.ndarray) -> np.ndarray:
    """d[C_X, C_Y, C_N]/dp at each angle (..., 3, 5), by central differences."""
    out = []
    for i in range(len(p)):
        h = 1e-4 * max(1.0, abs(p[i]))
        up, dn = p.copy(), p.copy()
        up[i] += h
        dn[i] -= h
        out.append((_blendermann(vessel, up)(gamma) - _blendermann(vessel, dn)(gamma)) / (2 * h))
    return np.stack(out, axis=-1)


@dataclass(frozen=True)
class _Rows:
    """The regression rows of the three DOFs, averaged over `n_avg` samples, kept by parts: each DOF's design columns
    (r, m) and targets (r,), and the rows' shares of each bias segment (r, n_seg), which are DOF j's bias columns
    (zero in the other DOFs' rows). A long log's dense (3 r, m + 3 n_seg) matrix is never formed: the normal
    equations are summed from the parts."""

    design: tuple[np.ndarray, np.ndarray, np.ndarray]
    y_dof: tuple[np.ndarray, np.ndarray, np.ndarray]
    shares: np.ndarray

    @property
    def y(self) -> np.ndarray:
        return np.concatenate(self.y_dof)

    @property
    def dof(self) -> np.ndarray:
        return np.repeat(np.arange(3), [len(y) for y in self.y_dof])

    def normal(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """X' W X and X' W y, W = diag(w[dof]) (one weight per DOF)."""
        m, n_seg = self.design[0].shape[1], self.shares.shape[1]
        A, b = np.zeros((m + 3 * n_seg,) * 2), np.zeros(m + 3 * n_seg)
        for j, (X, y) in enumerate(zip(self.design, self.y_dof, strict=True)):
            cols = m + 3 * np.arange(n_seg) + j
            A[:m, :m] += w[j] * (X.T @ X)
            cross = w[j] * (X.T @ self.shares)
            A[:m, cols] += cross
            A[cols, :m] += cross.T
            A[np.ix_(cols, cols)] += w[j] * (self.shares.T @ self.shares)
            b[:m] += w[j] * (X.T @ y)
            b[cols] += w[j] * (self.shares.T @ y)
        return A, b

    def fitted(self, theta: np.ndarray) -> np.ndarray:
        """X theta, the DOFs' rows one after the other."""
        m, n_seg = self.design[0].shape[1], self.shares.shape[1]
        bias = theta[m:].reshape(n_seg, 3) if n_seg else np.zeros((0, 3))
        return np.concatenate([X @ theta[:m] + self.shares @ bias[:, j] for j, X in enumerate(self.design)])


def _averaged_rows(per_dof: list[np.ndarray], offset: np.ndarray, tau_w: np.ndarray, shares: np.ndarray, n_avg: int,
                   keep: np.ndarray) -> _Rows:
    """The regression rows of all three DOFs, averaged over `n_avg` samples: y = tau_w - offset on the per-DOF
    design columns plus one bias column per DOF and segment (`shares`, from `segment_shares`)."""
    design = tuple(moving_average(per_dof[j], n_avg)[keep] for j in range(3))
    ys = tuple(moving_average(tau_w[:, j] - offset[:, j], n_avg)[keep] for j in range(3))
    return _Rows(design, ys, shares)


def segment_shares(seg: np.ndarray, n_seg: int, n_avg: int, keep: np.ndarray) -> np.ndarray:
    """(len(keep), n_seg): the share of each kept row's averaging window in each bias segment (`seg` ascending), as
    `moving_average` of the segment's indicator gives it (counts of samples, so exactly), without the indicator
    columns of the whole span."""
    n = len(seg)
    lo, hi = np.clip(keep - n_avg // 2, 0, n), np.clip(keep + n_avg - n_avg // 2, 0, n)
    first, end = (np.searchsorted(seg, np.arange(n_seg), side=side) for side in ("left", "right"))
    count = np.clip(np.minimum(hi[:, None], end) - np.maximum(lo[:, None], first), 0, None)
    return count / (hi - lo)[:, None]


def _dof_sigma(x: np.ndarray, dof: np.ndarray, centred: bool = False) -> np.ndarray:
    """Noise scale of each DOF's rows (standard deviation, or RMS about zero), never below 1 N."""
    return np.array([(np.std(x[dof == j]) if centred else np.sqrt(np.mean(x[dof == j] ** 2))) + 1.0
                     for j in range(3)])


def _ridge(rows: _Rows, mean0, prior_var, sigma):
    """Weighted least squares with a Gaussian prior; returns the estimate, its information matrix and residuals."""
    XtWX, XtWy = rows.normal(1.0 / sigma**2)
    A = XtWX + np.diag(1.0 / prior_var)
    theta = np.linalg.solve(A, XtWy + mean0 / prior_var)
    return theta, A, rows.y - rows.fitted(theta)


def fit_wind(vessel: Vessel, t: np.ndarray, eta: np.ndarray, nu: np.ndarray, thrust: np.ndarray,
             wind_ne: np.ndarray, valid: np.ndarray, config: WindFitConfig = WindFitConfig(),
             prior: WindPrior | None = None, columns: np.ndarray | None = None) -> WindFit:
    """Fit on the given samples (already restricted to the fit span by the caller); SI arrays on one grid.
    `prior` replaces the Blendermann prior, e.g. with the vessel's last good fit; `columns` (n, 3, N) is the
    per-sample thruster configuration where azimuth angles were logged."""
    dt = float(t[1] - t[0])
    nu_s = smooth(nu, dt, config.smooth_s)
    nu_dot = smooth(nu, dt, config.smooth_s, deriv=1)
    tau_w = nu_dot @ vessel.M.T + nu_s @ vessel.D.T - thrust_force(thrust, vessel.T, columns)
    speed, gamma = relative_wind(eta[:, 2], nu_s[:, 0], nu_s[:, 1], wind_ne[:, 0], wind_ne[:, 1])
    k = FourierWind.n_params(config.order)
    q = speed[:, None] ** 2 * vessel.wind_scale  # (n, 3)
    use = valid & np.all(np.isfinite(tau_w), axis=1) & np.isfinite(gamma)
    tau_w, q = np.where(use[:, None], tau_w, 0.0), np.where(use[:, None], q, 0.0)
    gamma_ok = np.where(use, np.nan_to_num(gamma), 0.0)
    n_avg = max(1, int(round(config.average_s / dt)))
    seg = np.floor((t - t[0]) / config.bias_segment_s).astype(int) if config.bias else np.zeros(len(t), int)
    n_seg = int(seg.max()) + 1 if config.bias else 0
    ok_avg = moving_average(use.astype(float), n_avg) > 0.999
    keep = np.flatnonzero(ok_avg)[:: max(1, n_avg // 2)]
    prior = WindPrior(prior_curve(vessel, config.order), BLENDERMANN_PRIOR) if prior is None else prior
    prior_source, prior = prior.source, prior.curve
    bias_var = np.tile(np.asarray(config.bias_prior_std_n) ** 2, n_seg)
    if config.form not in WIND_FORMS:
        raise ValueError(f"unknown wind curve form {config.form!r}")
    if config.form == "blendermann":
        fitted, cov, res, dof, sigma, bias = _fit_blendermann(vessel, q, gamma_ok, use, tau_w, seg, n_seg, n_avg,
                                                              keep, bias_var, config)
    else:
        fitted, cov, res, dof, sigma, bias = _fit_fourier(q, gamma_ok, use, tau_w, seg, n_seg, n_avg, keep, prior,
                                                          bias_var, config)
    # The residuals are correlated (wave drift, gusts): inflate the covariance by the AR(1) variance factor
    # (1 + rho) / (1 - rho) of the most correlated DOF, so the standard errors are not overconfident.
    cov = cov * max(ar1_inflation(res[dof == j]) for j in range(3))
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
                   (float(t[0]), float(t[-1])), bias, tuple(float(s) for s in sigma), tuple(flags), len(res),
                   prior_source, config.form)


def _fit_fourier(q, gamma, use, tau_w, seg, n_seg, n_avg, keep, prior, bias_var, config: WindFitConfig):
    """The Fourier form: linear in its coefficients, each DOF its own, with the prior curve as their mean."""
    k = FourierWind.n_params(config.order)
    slices = FourierWind(config.order, (0.0,) * k).slices
    shares = segment_shares(seg, n_seg, n_avg, keep)
    per_dof = []
    for j, b in enumerate(fourier_basis(gamma, config.order)):
        cols = np.zeros((len(gamma), k))
        cols[:, slices[j]] = np.where(use[:, None], q[:, j:j + 1] * b, 0.0)
        per_dof.append(cols)
    rows = _averaged_rows(per_dof, np.zeros_like(tau_w), tau_w, shares, n_avg, keep)
    y, dof = rows.y, rows.dof
    prior_theta = prior.theta if isinstance(prior, FourierWind) and prior.order == config.order else \
        FourierWind.project(prior, config.order).theta
    mean0 = np.concatenate([np.asarray(prior_theta), np.zeros(3 * n_seg)])
    prior_var = np.concatenate([np.full(k, config.prior_std**2), bias_var])
    sigma = _dof_sigma(y, dof, centred=True)
    for _ in range(2):  # estimate the noise level of each DOF, then refit with it
        theta, A, res = _ridge(rows, mean0, prior_var, sigma)
        sigma = _dof_sigma(res, dof)
    fitted = FourierWind(config.order, tuple(float(v) for v in theta[:k]))
    return fitted, np.linalg.inv(A), res, dof, sigma, theta[k:].reshape(-1, 3)


def _fit_blendermann(vessel, q, gamma, use, tau_w, seg, n_seg, n_avg, keep, bias_var, config: WindFitConfig):
    """Blendermann's parametric form, nonlinear in its five parameters (shared by the three DOFs), by
    Gauss-Newton with a Gaussian prior about the offshore-supply row; returned in Fourier form (projected, the
    covariance carried through the projection) so that everything downstream sees one form."""
    p0 = np.array([getattr(Blendermann(), name) for name in BLENDERMANN_PARAMS])
    lo, hi = np.array(BLENDERMANN_BOUNDS).T
    prior_var = np.concatenate([np.asarray(BLENDERMANN_PRIOR_STD) ** 2, bias_var])
    mean0 = np.concatenate([p0, np.zeros(3 * n_seg)])
    p, sigma = p0.copy(), None
    shares = segment_shares(seg, n_seg, n_avg, keep)
    for _ in range(8):
        C = _blendermann(vessel, p)(gamma)
        J = _blendermann_jacobian(vessel, p, gamma)  # (n, 3, 5)
        per_dof = [np.where(use[:, None], q[:, j:j + 1] * J[:, j, :], 0.0) for j in range(3)]
        offset = np.where(use[:, None], q * C, 0.0) - np.stack([per_dof[j] @ p for j in range(3)], axis=1)
        rows = _averaged_rows(per_dof, offset, tau_w, shares, n_avg, keep)
        dof = rows.dof
        if sigma is None:
            sigma = _dof_sigma(rows.y, dof, centred=True)
        theta, A, res = _ridge(rows, mean0, prior_var, sigma)
        sigma = _dof_sigma(res, dof)
        step = np.clip(theta[:5], lo, hi) - p
        p = p + step
        if np.max(np.abs(step)) < 1e-4:
            break
    cov_p = np.linalg.inv(A)
    # The Fourier projection is linear, so cov(theta) = D cov(p) D' with D the projection of dC/dp
    order, k = config.order, FourierWind.n_params(config.order)
    D = np.column_stack([FourierWind.project(lambda g, i=i: _blendermann_jacobian(vessel, p, g)[..., i], order).theta
                         for i in range(len(p))])  # (k, 5)
    T = np.zeros((k + 3 * n_seg, 5 + 3 * n_seg))
    T[:k, :5] = D
    T[k:, 5:] = np.eye(3 * n_seg)
    fitted = FourierWind.project(_blendermann(vessel, p), order)
    return fitted, T @ cov_p @ T.T, res, dof, sigma, theta[5:].reshape(-1, 3)
