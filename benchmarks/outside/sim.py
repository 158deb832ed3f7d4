"""A closed DP loop around an MCSimPython hull in JONSWAP seas: wind, current, wave loads, controller, azimuth
allocation, thruster lag and failures, at full scale.

The hull (6-DOF, its mass, damping and restoring) and its first-order wave loads are MCSimPython's own classes. Its
second-order slow drift is MCSimPython's QTF diagonal under Newman's approximation, evaluated in the factorised form
Re[(sum_i a_i q_i z_i) conj(sum_j a_j z_j)], which equals its double sum over wave pairs (`WaveLoad.
second_order_loads`) by algebra, Newman's Q_ij being (q_i + q_j) / 2, at O(N) a step instead of O(N^2).

One change from MCSimPython 0.1.6: there the first-order loads take each component's phase as cos(w t - eps - ...)
and the slow drift as exp(i (w t + eps)), so the drift follows the wave groups of the same sea run backwards in
time, not the groups that move the hull (their envelopes correlate at about 0.1). Here the drift takes
z_i = exp(i (w_i t - eps_i)), the first-order loads' own phases: the slow drift rises and falls with the wave
groups, as it does at sea, with the same spectrum and size as before.
"""

from __future__ import annotations

import contextlib
import io
from dataclasses import dataclass

import numpy as np

from .hulls import Hull, Thruster

RHO_AIR = 1.226
SCALE_EXP = np.array([3.0, 3.0, 3.0, 4.0, 4.0, 4.0])  # force, force, force, moment x 3: Froude exponents of tau
THRUSTER_TIME_CONSTANT_S = 2.0
THRUSTER_RATE_PER_S = 0.10  # of rating
AZIMUTH_RATE_DEG_S = 12.0  # MCSimPython's CSAD alpha_dot_max (2 rad/s at 1:90) at full scale
ANGLE_DEADBAND = 0.01  # of rating: below this demand an azimuth keeps its angle


@dataclass(frozen=True)
class Sea:
    hs_m: float
    tp_s: float
    to_deg: float  # the waves go towards (NED, clockwise from north)
    gamma: float = 3.3
    components: int = 80


@dataclass(frozen=True)
class Weather:
    sea: Sea
    wind_mps: float
    wind_from_deg: float
    current_mps: float
    current_to_deg: float
    second_order: bool = True


@dataclass(frozen=True)
class Run:
    """Histories on the simulation grid, full scale, SI."""

    t: np.ndarray  # (n,)
    eta: np.ndarray  # (n, 3) x, y, psi of the 6-DOF hull (wave motion in it)
    nu: np.ndarray  # (n, 3) u, v, r
    command_n: np.ndarray  # (n, N)
    angle_rad: np.ndarray  # (n, N) commanded direction of thrust
    effectiveness: np.ndarray  # (n, N)
    wind_speed: np.ndarray
    wind_from: np.ndarray
    setpoint: np.ndarray  # (3,)
    drift_n: np.ndarray  # (n, 3) second-order wave force on the hull (surge, sway, yaw), full scale


def wind_coefficients(gamma: np.ndarray) -> np.ndarray:
    """(.., 3) C_X, C_Y, C_N of a drillship-like superstructure at the angle the wind comes from (rad, clockwise from
    the bow): ours, not Blendermann's form."""
    g = np.asarray(gamma)
    return np.stack([-0.55 * np.cos(g) - 0.10 * np.cos(3 * g),
                     -0.80 * np.sin(g) - 0.06 * np.sin(3 * g),
                     -0.09 * np.sin(2 * g) - 0.02 * np.sin(g)], axis=-1)


def harris_gusts(rng, t: np.ndarray, mean_mps: float, components: int = 60) -> np.ndarray:
    """Wind speed with gusts from the Harris spectrum (surface drag 0.002, length 1800 m), random phases."""
    f = np.geomspace(0.0015, 0.5, components)
    df = np.gradient(f)
    x = 1800.0 * f / max(mean_mps, 0.5)
    s = 4.0 * 0.002 * 1800.0 * mean_mps / (2.0 + x * x) ** (5.0 / 6.0)
    amp = np.sqrt(2.0 * s * df)
    phase = rng.uniform(0.0, 2 * np.pi, components)
    gust = (amp[:, None] * np.cos(2 * np.pi * f[:, None] * t[None, :] + phase[:, None])).sum(axis=0)
    return np.maximum(mean_mps + gust, 0.0)


def _wrap(a):
    return np.pi - np.mod(np.pi - a, 2 * np.pi)


class Waves:
    """MCSimPython's wave loads on the hull at its own scale, returned at full scale."""

    def __init__(self, hull: Hull, sea: Sea, rng, second_order: bool):
        from MCSimPython.waves import JONSWAP, WaveLoad

        lam = hull.scale
        w_full = np.linspace(0.25, 1.6, sea.components)
        w_full = w_full + rng.uniform(-0.5, 0.5, sea.components) * (w_full[1] - w_full[0])  # no repeat period
        dw = np.gradient(w_full)
        _, spec = JONSWAP(w_full)(sea.hs_m, sea.tp_s, gamma=sea.gamma)
        amp_full = np.sqrt(2.0 * spec * dw)
        self.lam, self.second_order = lam, second_order
        self.w = w_full * np.sqrt(lam)  # model-scale frequencies
        self.amp = amp_full / lam
        self.eps = rng.uniform(0.0, 2 * np.pi, sea.components)
        angles = np.full(sea.components, np.deg2rad(sea.to_deg))
        with contextlib.redirect_stdout(io.StringIO()):
            self.load = WaveLoad(self.amp, self.w, self.eps, angles, hull.config_file, qtf_method="Newman")
        q = self.load._Q  # (6, 360 headings, N, N): Newman's mean of the diagonal
        self.qdiag = np.einsum("dhii->dhi", q)  # (6, 360, N)
        self.force_scale = lam ** SCALE_EXP

    def first_order(self, t_model: float, eta_model: np.ndarray) -> np.ndarray:
        return self.load.first_order_loads(t_model, eta_model)

    def slow_drift(self, t_model: float, heading: float) -> np.ndarray:
        """Newman's slow drift at model scale, as `WaveLoad.second_order_loads` computes it (same heading bin), from
        the wave groups of the first-order loads (their phase convention, w t - eps; see the module's note)."""
        if not self.second_order:
            return np.zeros(6)
        rel = np.mean(self.load._relative_incident_angle(heading))
        h = int(np.argmin(np.abs(np.linspace(0, 2 * np.pi, 360) - rel)))
        z = np.exp(1j * (self.w * t_model - self.eps))
        b = self.amp @ z
        a = (self.qdiag[:, h, :] * self.amp) @ z
        return np.real(a * np.conj(b))


def _allocation(thrusters: tuple[Thruster, ...]):
    """Weighted pseudo-inverse over each azimuth's (fx, fy) and each tunnel's force: (2 x azimuths + tunnels) x 3."""
    cols, owner = [], []
    for j, th in enumerate(thrusters):
        if th.kind == "azimuth":
            cols += [[1.0, 0.0, -th.y_m], [0.0, 1.0, th.x_m]]
            owner += [(j, 0), (j, 1)]
        else:
            a = np.deg2rad(th.angle_deg)
            cols.append([np.cos(a), np.sin(a), th.x_m * np.sin(a) - th.y_m * np.cos(a)])
            owner.append((j, 2))
    B = np.array(cols).T
    w = np.array([thrusters[j].max_thrust_n ** 2 for j, _ in owner])
    Winv = np.diag(w)
    return Winv @ B.T @ np.linalg.inv(B @ Winv @ B.T), owner


@dataclass(frozen=True)
class Controller:
    kp: np.ndarray
    kd: np.ndarray
    ki: np.ndarray


def design_controller(M: np.ndarray, D: np.ndarray, bandwidth_rad_s: float) -> Controller:
    """PID by pole placement on the vessel file's surge, sway and yaw (what a DP designer has)."""
    m, d = np.diag(M), np.diag(D)
    w = bandwidth_rad_s * np.array([1.0, 1.0, 4.0 / 3.0])
    kp = m * w * w
    return Controller(kp=kp, kd=np.maximum(2 * 0.9 * m * w - d, 0.0), ki=kp * w / 10.0)


def effectiveness(failures: list[dict], names: list[str], t: np.ndarray, factors: np.ndarray) -> np.ndarray:
    eff = np.ones((len(t), len(names)))
    for f in failures:
        j = names.index(f["thruster"])
        on = (t >= f["onset_s"]) & (t < (f.get("end_s") or np.inf))
        eff[on, j] = np.minimum(eff[on, j], f["effectiveness"])
    return eff * factors


def simulate(hull: Hull, weather: Weather, failures: list[dict], duration_s: float, seed: int,
             heading_deg: float, thrust_factors: np.ndarray, dt: float = 0.2, warmup_s: float = 300.0) -> Run:
    """The closed loop for `duration_s` after a discarded warm-up that lets DP settle."""
    rng = np.random.default_rng(seed)
    lam = hull.scale
    sq = np.sqrt(lam)
    warm = int(round(warmup_s / dt))
    n = int(round(duration_s / dt)) + 1 + warm
    t_all = (np.arange(n) - warm) * dt
    names = [th.name for th in hull.thrusters]
    N = len(names)
    eff = effectiveness(failures, names, np.maximum(t_all, 0.0), thrust_factors)
    ws = harris_gusts(rng, t_all, weather.wind_mps)
    wander = np.deg2rad(4.0) * np.sin(2 * np.pi * t_all / rng.uniform(1200, 2400) + rng.uniform(0, 2 * np.pi))
    wf = _wrap(np.deg2rad(weather.wind_from_deg) + wander)
    waves = Waves(hull, weather.sea, rng, weather.second_order)
    with contextlib.redirect_stdout(io.StringIO()):
        model = hull.model(dt / sq)
    M3, D3 = hull.matrices_3dof
    ctl = design_controller(M3, D3, hull.bandwidth_rad_s)
    alloc, owner = _allocation(hull.thrusters)
    umax = np.array([th.max_thrust_n for th in hull.thrusters])
    azi = np.array([th.kind == "azimuth" for th in hull.thrusters])
    angle = np.deg2rad([th.angle_deg for th in hull.thrusters])
    xs, ys = np.array([th.x_m for th in hull.thrusters]), np.array([th.y_m for th in hull.thrusters])
    sp = np.array([0.0, 0.0, np.deg2rad(heading_deg)])
    eta6 = np.zeros(6)
    eta6[5] = sp[2]
    model.set_eta(eta6.copy())
    uc_model = weather.current_mps / sq
    beta_c = np.deg2rad(weather.current_to_deg)
    filt = np.tile(sp, (2, 1)).astype(float)  # low-pass state: position and its rate
    filt[1] = 0.0
    integ = np.zeros(3)
    integ_max = 0.3 * (umax.sum()) / np.maximum(ctl.ki, 1e-9)
    f_act = np.zeros(N)
    ang_act = angle.copy()
    turn = np.deg2rad(AZIMUTH_RATE_DEG_S) * dt
    lag, rate = dt / THRUSTER_TIME_CONSTANT_S, THRUSTER_RATE_PER_S * umax * dt
    out_eta, out_nu = np.zeros((n, 3)), np.zeros((n, 3))
    out_cmd, out_ang, out_drift = np.zeros((n, N)), np.zeros((n, N)), np.zeros((n, 3))
    wf_ = hull.wave_filter_rad_s
    for k in range(n):
        eta_m, nu_m = model.get_eta(), model.get_nu()
        eta = np.array([eta_m[0] * lam, eta_m[1] * lam, _wrap(eta_m[5])])
        nu = np.array([nu_m[0] * sq, nu_m[1] * sq, nu_m[5] / sq])
        out_eta[k], out_nu[k] = eta, nu
        # wave filter: second-order low-pass of the measured pose (heading unwrapped about the filter's)
        meas = eta.copy()
        meas[2] = filt[0, 2] + _wrap(eta[2] - filt[0, 2])
        acc = wf_ * wf_ * (meas - filt[0]) - 2 * 0.7 * wf_ * filt[1]
        filt[1] += dt * acc
        filt[0] += dt * filt[1]
        c, s = np.cos(filt[0, 2]), np.sin(filt[0, 2])
        en, ee, ep = filt[0, 0] - sp[0], filt[0, 1] - sp[1], _wrap(filt[0, 2] - sp[2])
        e_b = np.array([c * en + s * ee, -s * en + c * ee, ep])
        v_b = np.array([c * filt[1, 0] + s * filt[1, 1], -s * filt[1, 0] + c * filt[1, 1], filt[1, 2]])
        integ = np.clip(integ + e_b * dt, -integ_max, integ_max)
        # wind: true load, and the controller's feed-forward from the measured wind with its own rougher curves
        wn, we = ws[k] * np.cos(wf[k] + np.pi), ws[k] * np.sin(wf[k] + np.pi)
        ce, se = np.cos(eta[2]), np.sin(eta[2])
        air_u = ce * wn + se * we - nu[0]
        air_v = -se * wn + ce * we - nu[1]
        gam = np.arctan2(-air_v, -air_u)
        q = 0.5 * RHO_AIR * (air_u * air_u + air_v * air_v)
        areas = np.array([hull.frontal_area_m2, hull.lateral_area_m2, hull.lateral_area_m2 * hull.length_overall_m])
        tau_wind = q * areas * wind_coefficients(gam)
        g_ff = np.arctan2(-(-se * wn + ce * we), -(ce * wn + se * we))
        q_ff = 0.5 * RHO_AIR * ws[k] ** 2
        tau_ff = 0.85 * q_ff * areas * np.array([-0.6 * np.cos(g_ff), -0.8 * np.sin(g_ff), -0.08 * np.sin(2 * g_ff)])
        tau_c = -ctl.kp * e_b - ctl.kd * v_b - ctl.ki * integ - tau_ff
        virt = alloc @ tau_c
        cmd = np.zeros(N)
        for i, (j, part) in enumerate(owner):
            if part == 2:
                cmd[j] = np.clip(virt[i], -umax[j], umax[j])
        for j in np.flatnonzero(azi):
            fx, fy = virt[[i for i, (jj, p) in enumerate(owner) if jj == j]]
            if np.hypot(fx, fy) > ANGLE_DEADBAND * umax[j]:
                angle[j] = _wrap(angle[j] + np.clip(_wrap(np.arctan2(fy, fx) - angle[j]), -turn, turn))
            cmd[j] = np.clip(fx * np.cos(angle[j]) + fy * np.sin(angle[j]), 0.0, umax[j])
        out_cmd[k], out_ang[k] = cmd, angle
        f_act = f_act + np.clip((cmd - f_act) * lag, -rate, rate)
        ang_act = ang_act + _wrap(angle - ang_act) * min(1.0, dt / 1.0)
        d = eff[k] * f_act
        tau_thr = np.array([d @ np.cos(ang_act), d @ np.sin(ang_act),
                            d @ (xs * np.sin(ang_act) - ys * np.cos(ang_act))])
        t_m = t_all[k] / sq
        drift = waves.slow_drift(t_m, eta_m[5]) * waves.force_scale
        out_drift[k] = drift[[0, 1, 5]]
        tau6 = waves.first_order(t_m, eta_m) + drift / waves.force_scale
        tau6[[0, 1, 5]] += np.array([tau_thr[0] + tau_wind[0], tau_thr[1] + tau_wind[1],
                                     tau_thr[2] + tau_wind[2]]) / lam ** SCALE_EXP[[0, 1, 5]]
        model.integrate(uc_model, beta_c, tau6)
    keep = slice(warm, None)
    return Run(t=t_all[keep], eta=out_eta[keep], nu=out_nu[keep], command_n=out_cmd[keep], angle_rad=out_ang[keep],
               effectiveness=eff[keep], wind_speed=ws[keep], wind_from=wf[keep], setpoint=sp, drift_n=out_drift[keep])
