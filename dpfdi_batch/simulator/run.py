"""The closed-loop DP simulation: vessel, environment, controller, thrusters and failures.

Richer than the detection model on purpose: quadratic damping, current (damping on the relative
velocity), slowly varying wave-drift force, gusts, thruster lag and rate limits. The time loop is
inherent to a closed loop; everything that does not depend on the state is generated before it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.vessel import Vessel
from .control import allocation_matrix, pole_placement, redistributed_allocation, turning_allocation
from .environment import gauss_markov, wave_drift, wind_series
from .physics import TABLE_ROW, TrueWind, thrust_columns, vessel_thrust_columns, wind_load_scale
from .physics import wrap_angle as wrap
from .scenario import Scenario

THRUSTER_TIME_CONSTANT_S = 1.5
THRUSTER_RATE_FRACTION_PER_S = 0.2  # of max thrust per second
AZIMUTH_RATE_DEG_S = 10.0  # how fast a turning azimuth thruster turns


@dataclass(frozen=True)
class SimResult:
    """Time histories on the simulation grid (SI): the truth that sensors then sample."""

    t: np.ndarray  # (n,) s since start
    eta: np.ndarray  # (n, 3) x, y, psi
    nu: np.ndarray  # (n, 3) u, v, r
    command_n: np.ndarray  # (n, N) commanded thrust
    delivered_n: np.ndarray  # (n, N) thrust actually delivered
    effectiveness: np.ndarray  # (n, N) delivered per newton commanded: the failure times the thrust factor
    wind_speed: np.ndarray  # (n,) true wind speed, m/s
    wind_from: np.ndarray  # (n,) direction the wind comes from, rad
    setpoint: np.ndarray  # (n, 3)
    angle_rad: np.ndarray | None = None  # (n, N) commanded direction of thrust where azimuths turn, else None


def effectiveness_history(scenario: Scenario, vessel: Vessel, t: np.ndarray) -> np.ndarray:
    """(n, N) delivered fraction of each thruster's command from the scenario's failures."""
    eff = np.ones((len(t), len(vessel.thrusters)))
    for f in scenario.failures:
        if f.thruster not in vessel.names:
            raise ValueError(f"scenario {scenario.name}: failure names unknown thruster {f.thruster!r}; "
                             f"the vessel has {list(vessel.names)}")
        j = vessel.names.index(f.thruster)
        end = np.inf if f.end_s is None else f.end_s
        on = (t >= f.onset_s) & (t < end)
        eff[on, j] = np.minimum(eff[on, j], f.effectiveness)
    return eff


def setpoint_history(scenario: Scenario, t: np.ndarray) -> np.ndarray:
    """(n, 3) DP setpoint: origin and the initial heading, then each change from its time on."""
    sp = np.zeros((len(t), 3))
    sp[:, 2] = np.deg2rad(scenario.initial_psi_deg)
    for c in scenario.setpoints:
        sp[t >= c.t_s] = (c.x_m, c.y_m, np.deg2rad(c.psi_deg))
    return sp


def _curve_table(curve, n: int = 3601):
    g = np.linspace(-np.pi, np.pi, n)
    return curve(g), (n - 1) / (2 * np.pi)


def simulate_run(scenario: Scenario, vessel: Vessel, curve=None) -> SimResult:
    """Run the closed loop for the scenario's duration at its step dt_s."""
    rng = np.random.default_rng(scenario.seed)
    dt = scenario.dt_s
    # A warm-up before t = 0 (discarded) lets the DP loop settle, as in a log that starts mid-operation; the
    # failures and setpoints at t = 0 hold through it, so a thruster degraded from the start is so in it too.
    warm = int(round(scenario.warmup_s / dt))
    n = int(round(scenario.duration_s / dt)) + 1 + warm
    t_all = (np.arange(n) - warm) * dt
    t = np.maximum(t_all, 0.0)
    curve = curve or scenario.wind_curve(vessel.frontal_area_m2, vessel.lateral_area_m2)
    table, per_rad = _curve_table(curve)
    ws, wf = wind_series(rng, n, dt, scenario.wind_speed_mps, np.deg2rad(scenario.wind_from_deg),
                         scenario.gust_intensity, scenario.gust_time_constant_s,
                         np.deg2rad(scenario.wind_wander_deg), scenario.wind_wander_time_constant_s)
    wind_n, wind_e = ws * np.cos(wf + np.pi), ws * np.sin(wf + np.pi)
    drift = gauss_markov(rng, n, dt, scenario.drift_time_constant_s, 1.0, 3) * np.asarray(scenario.drift_force_std_n)
    if scenario.sea_hs_m > 0:  # its own generator, so that a scenario without a sea keeps every number it had
        tp = scenario.sea_tp_s or 4.8 * np.sqrt(scenario.sea_hs_m) + 1.0
        rel = np.deg2rad(scenario.sea_from_deg - scenario.initial_psi_deg)
        drift = drift + wave_drift(np.random.default_rng([scenario.seed, 15485863]), t_all, scenario.sea_hs_m, tp,
                                   rel, vessel.length_pp_m, vessel.beam_m)
    cur_to = np.deg2rad(scenario.current_to_deg)
    vc_n, vc_e = scenario.current_speed_mps * np.cos(cur_to), scenario.current_speed_mps * np.sin(cur_to)
    eff = effectiveness_history(scenario, vessel, t)
    sp = setpoint_history(scenario, t)
    # The controller is designed from the vessel file; the hull it drives is the scenario's truth.
    gains = pole_placement(vessel)
    A = allocation_matrix(vessel)
    redistribute = scenario.allocation == "redistributed"
    astern = np.array([th.astern_n for th in vessel.thrusters])
    turning = turning_allocation(vessel) if scenario.azimuths == "turning" else None
    T = vessel_thrust_columns(vessel)
    umax = vessel.max_thrust_n
    thrust_factor = scenario.thrust_factor_array(len(umax))
    Minv = np.linalg.inv(vessel.M * scenario.mass_factor)
    D = vessel.D * scenario.damping_factor
    Dq = np.diag(np.diag(D))  # quadratic damping, N/(m/s)^2: equal to linear at 1 m/s
    ws_scale = wind_load_scale(vessel, scenario.wind_area_factor)
    # Wind feed-forward from the measured wind at the setpoint heading, vessel at rest, with the controller's
    # own idea of the wind load: the vessel file's areas and either the true curves or the table row.
    ff_curve = curve if scenario.feedforward == "truth" else TrueWind(
        **TABLE_ROW, frontal_area_m2=vessel.frontal_area_m2, lateral_area_m2=vessel.lateral_area_m2)
    c_sp, s_sp = np.cos(sp[:, 2]), np.sin(sp[:, 2])
    g_ff = -np.arctan2(-(-s_sp * wind_n + c_sp * wind_e), -(c_sp * wind_n + s_sp * wind_e))
    tau_ff = -(ws[:, None] ** 2) * wind_load_scale(vessel) * ff_curve(g_ff)

    eta = np.zeros((n, 3))
    nu = np.zeros((n, 3))
    cmd = np.zeros((n, len(umax)))
    f = np.zeros(len(umax))
    delivered = np.zeros((n, len(umax)))
    file_angles = np.array([th.angle_rad for th in vessel.thrusters])
    angle = file_angles.copy()  # commanded direction of each thruster (azimuths turn when `turning`)
    angles = np.tile(file_angles, (n, 1)) if turning is not None else None
    turn = np.deg2rad(AZIMUTH_RATE_DEG_S) * dt
    Tk = T.copy()
    x = sp[0].copy()
    v = np.zeros(3)
    integ = np.zeros(3)
    kp, kd, ki = gains.kp, gains.kd, gains.ki
    integ_max = 0.5 * (np.abs(T) @ umax) / np.maximum(ki, 1e-9)  # anti-windup: half the capacity per DOF
    if turning is not None:
        azi_x = np.array([vessel.thrusters[j].x_m for j in turning.azimuths])
        azi_y = np.array([vessel.thrusters[j].y_m for j in turning.azimuths])
    lag = dt / THRUSTER_TIME_CONSTANT_S
    rate = THRUSTER_RATE_FRACTION_PER_S * umax * dt
    for k in range(n):
        eta[k], nu[k] = x, v
        c, s = np.cos(x[2]), np.sin(x[2])
        en, ee, ep = x[0] - sp[k, 0], x[1] - sp[k, 1], wrap(x[2] - sp[k, 2])
        e_b = np.array([c * en + s * ee, -s * en + c * ee, ep])
        integ = np.clip(integ + e_b * dt, -integ_max, integ_max)
        tau_c = -kp * e_b - kd * v - ki * integ + tau_ff[k]
        if redistribute:  # the DP knows a tripped thruster (it delivers nothing) and allocates without it
            u = redistributed_allocation(T, tau_c, umax, -astern, eff[k] > 0, umax)
        elif turning is None:
            u = np.clip(A @ tau_c, -umax, umax)
        else:  # azimuths turn towards the direction of their allocated force and push along where they point
            virtual = turning.A @ tau_c
            u = np.where(turning.fixed >= 0, virtual[np.maximum(turning.fixed, 0)], 0.0)
            fx, fy = virtual[turning.ax], virtual[turning.ay]
            a = angle[turning.azimuths]
            a = wrap(a + np.clip(wrap(np.arctan2(fy, fx) - a), -turn, turn))
            angle[turning.azimuths] = a
            u[turning.azimuths] = np.maximum(fx * np.cos(a) + fy * np.sin(a), 0.0)
            u = np.clip(u, -umax, umax)
            angles[k] = angle
            Tk[:, turning.azimuths] = thrust_columns(azi_x, azi_y, a)
        cmd[k] = u
        f = f + np.clip((u - f) * lag, -rate, rate)
        delivered[k] = d_k = eff[k] * thrust_factor * f
        # relative wind and true load from the tabulated curve
        urw = v[0] - (c * wind_n[k] + s * wind_e[k])
        vrw = v[1] - (-s * wind_n[k] + c * wind_e[k])
        g = -np.arctan2(vrw, urw)
        tau_w = (urw * urw + vrw * vrw) * ws_scale * table[int(round((g + np.pi) * per_rad))]
        vr = v - np.array([c * vc_n + s * vc_e, -s * vc_n + c * vc_e, 0.0])
        force = Tk @ d_k + tau_w + drift[k] - D @ vr - Dq @ (np.abs(vr) * vr)
        v = v + dt * (Minv @ force)
        x = x + dt * np.array([c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]])
        x[2] = wrap(x[2])
    keep = slice(warm, None)
    return SimResult(t=t_all[keep], eta=eta[keep], nu=nu[keep], command_n=cmd[keep], delivered_n=delivered[keep],
                     effectiveness=(eff * thrust_factor)[keep], wind_speed=ws[keep], wind_from=wf[keep],
                     setpoint=sp[keep], angle_rad=None if angles is None else angles[keep])
