"""The station-keeping reserve over a voyage: the environmental load the DP was countering at each sample (the wind
load of the voyage's curves at the measured relative wind, plus the slowly varying force the healthy model cannot
explain: current and wave drift), and the largest multiple of it the thrusters could counter intact, with the worst
single thruster lost, and after each episode's failure (model.capability). With it, the capability plot: for each
relative wind direction, the highest wind speed held at the voyage's current and drift."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..model.capability import Capability, CapabilityError, capability, single_failures, worst_single_failure
from ..model.dynamics import Model, wind_load
from .analysis import Analysis, Episode, episode_mask
from .detection import equation_error, equation_wind_load, trailing_bias

LOAD_MEMORY_S = 300.0  # the drift force's memory where the method learns no bias of its own
BEFORE_S = 60.0  # the load just before an onset: its mean over this much usable time
POLAR_STEP_DEG = 10.0
BASIS = ("environmental load = the wind load of the voyage's curves at the measured relative wind plus the force the "
         "healthy model cannot explain, averaged over the bias memory (current, wave drift); reserve = the largest "
         "multiple of it the thrusters could counter within their ratings (azimuths whose angle the log carries free "
         "to turn, the others along their vessel-file direction as the model has them; astern ratings where the "
         "vessel file gives them; no forbidden zones), at most 10; over the log outside its episodes")


@dataclass(frozen=True)
class EpisodeReserve:
    before: float | None  # intact, at the load just before the onset
    after: float | None  # the same load with the failed thruster at its estimated effectiveness
    lost: str | None  # which thruster the "after" case takes out (the group's worst member when undecided)


@dataclass(frozen=True)
class VoyageReserve:
    load: np.ndarray  # (n, 3) N, N, N m acting on the hull; NaN where not estimated (gaps, episodes)
    intact: np.ndarray  # (n,)
    worst: np.ndarray  # (n,) with the worst single thruster lost
    worst_thruster: np.ndarray  # (n,) its index into the vessel's thrusters
    names: tuple[str, ...]
    episodes: tuple[EpisodeReserve, ...]
    polar_deg: np.ndarray  # (m,) where the relative wind comes from, clockwise off the bow: 0 head wind, 90 from
    # starboard (the model's gamma_rw is its negative)
    polar: dict[str, np.ndarray]  # case label -> (m,) highest wind speed held, m/s
    drift_n: np.ndarray  # (3,) the current and drift load of the plot: the median over the log
    worst_case: str  # the thruster whose loss leaves the least reach on the plot (the mean of its speeds)
    as_estimated: np.ndarray | None = None  # (n,) each thruster at its effectiveness over the log (thruster_health)

    def as_dict(self) -> dict:
        """The summary's `reserve` (contract 1.2): intact and worst single failure over the log, {min, median}."""
        ok = np.isfinite(self.intact)
        if not ok.any():
            return {}
        worst = np.where(np.isfinite(self.worst), self.worst, np.inf)
        at = int(np.argmin(np.where(ok, worst, np.inf)))
        out = {"intact": _stats(self.intact[ok]),
               "worst_single_failure": {**_stats(self.worst[ok & np.isfinite(self.worst)]),
                                        "thruster": self.names[int(self.worst_thruster[at])]}}
        if self.as_estimated is not None:
            out["as_estimated"] = _stats(self.as_estimated[ok])  # this tool's: each thruster as thruster_health has it
        return {**out, "samples": int(ok.sum()), "basis": BASIS}


def _stats(x: np.ndarray) -> dict:
    return {"min": round(float(x.min()), 3), "median": round(float(np.median(x)), 3)} if len(x) else {}


def turning_azimuths(analysis: Analysis) -> np.ndarray:
    """(N,) the azimuths the log shows turning (it carries their angle): free in their disc; an azimuth without a
    logged angle pushes along its vessel-file direction, as the analysis's model has it."""
    logged = np.isfinite(analysis.voyage.thrust_angles).any(axis=0)
    return np.array([t.kind == "azimuth" for t in analysis.voyage.vessel.thrusters]) & logged


def environmental_load(analysis: Analysis) -> np.ndarray:
    """(n, 3) the load the DP was countering (N, N, N m): wind from the voyage's curves plus the trailing mean of the
    unexplained force; NaN in gaps and episodes, where that force holds the failure too."""
    model, drive, voyage = analysis.model, analysis.drive, analysis.voyage
    cal = analysis.calibration
    tau_w = equation_wind_load(model, drive)
    err = cal.err if cal is not None and cal.err is not None else equation_error(model, drive, tau_w)
    n = len(err)
    usable = voyage.valid & ~episode_mask(n, [e.span for e in analysis.episodes], analysis.verdicts.starts)
    memory_s = analysis.method.bias_memory_s if analysis.method.bias else LOAD_MEMORY_S
    drift = trailing_bias(err, usable, np.arange(n), max(1, int(round(memory_s / voyage.dt))))
    return np.where(usable[:, None], tau_w + drift, np.nan)


def _episode_reserve(analysis: Analysis, e: Episode, load: np.ndarray, intact: Capability,
                     turning: np.ndarray) -> EpisodeReserve:
    vessel, dt, t = analysis.voyage.vessel, analysis.voyage.dt, analysis.voyage.t_s
    # the onset's sample (a voyage cut to a --from/--to window keeps the log's times, so not onset / dt)
    i0 = int(np.searchsorted(t, e.onset_s)) if e.onset_s is not None else int(analysis.verdicts.starts[e.span.first])
    before = load[max(0, i0 - int(round(BEFORE_S / dt))): i0]
    before = before[np.isfinite(before).all(axis=1)]
    if not len(before):
        return EpisodeReserve(None, None, e.thruster)
    tau = before.mean(axis=0)[None]
    members = [e.thruster] if e.thruster else [t.name for t in vessel.thrusters if e.group and t.group == e.group]
    eff = 0.0 if e.effectiveness is None else float(np.clip(e.effectiveness, 0.0, 1.0))
    after, lost = None, None
    for name in members:
        share = np.array([eff if t.name == name else 1.0 for t in vessel.thrusters])
        try:
            r = float(capability(vessel, share, f"{name} at {eff:.0%}", turning=turning).reserve(tau)[0])
        except CapabilityError:
            r = 0.0
        if after is None or r < after:
            after, lost = r, name
    return EpisodeReserve(round(float(intact.reserve(tau)[0]), 3), None if after is None else round(after, 3), lost)


def wind_reach(model: Model, cap: Capability | None, drift: np.ndarray, from_deg: np.ndarray) -> np.ndarray:
    """(m,) the highest wind speed (m/s) the thrusters of `cap` hold from each direction (deg, where the relative
    wind comes from, clockwise off the bow) with the `drift` load (N, N, N m) beside it; 0 without a polytope."""
    from_deg = np.asarray(from_deg, dtype=float)
    if cap is None:
        return np.zeros(len(from_deg))
    unit = wind_load(model.wind_scale, model.wind_curve, np.ones(len(from_deg)), np.deg2rad(-from_deg))
    return np.sqrt(cap.largest_scale(drift, unit))


def voyage_reserve(analysis: Analysis) -> VoyageReserve:
    """The reserve of the voyage at every sample, at each episode, and its capability plot; raises CapabilityError
    when even the intact thrusters cannot push every way."""
    vessel, model = analysis.voyage.vessel, analysis.model
    load = environmental_load(analysis)
    turning = turning_azimuths(analysis)
    intact = capability(vessel, turning=turning)
    failures = single_failures(vessel, turning=turning)
    worst, worst_i = worst_single_failure(load, failures)
    episodes = tuple(_episode_reserve(analysis, e, load, intact, turning) for e in analysis.episodes)
    drift = np.nan_to_num(np.nanmedian(load - equation_wind_load(model, analysis.drive), axis=0)
                          if np.isfinite(load).any() else np.zeros(3))
    deg = np.arange(0.0, 360.0, POLAR_STEP_DEG)
    by_worst = min(failures, key=lambda k: float(wind_reach(model, failures[k], drift, deg).mean()))
    cases = {"intact": intact, f"worst single failure ({by_worst} lost)": failures[by_worst],
             **_episode_cases(analysis, episodes, turning)}
    polar = {label: wind_reach(model, cap, drift, deg) for label, cap in cases.items()}
    return VoyageReserve(load, intact.reserve(load), worst, worst_i, vessel.names, episodes, deg, polar, drift,
                         by_worst, _as_estimated(analysis, load, turning))


def _as_estimated(analysis: Analysis, load: np.ndarray, turning: np.ndarray) -> np.ndarray | None:
    """(n,) the reserve with each thruster at its effectiveness over the log (None without thruster health)."""
    if analysis.health is None:
        return None
    try:
        return capability(analysis.voyage.vessel, np.clip(analysis.health.effectiveness, 0.0, 1.0), "as estimated",
                          turning=turning).reserve(load)
    except CapabilityError:
        return np.zeros(len(load))


def _episode_cases(analysis: Analysis, episodes: tuple[EpisodeReserve, ...],
                   turning: np.ndarray) -> dict[str, Capability | None]:
    """Each episode's failure as a case of the capability plot: its thruster at its estimated effectiveness."""
    vessel, out = analysis.voyage.vessel, {}
    for k, (e, er) in enumerate(zip(analysis.episodes, episodes, strict=True), 1):
        if er.lost is None:
            continue
        eff = max(0.0, e.effectiveness or 0.0)
        share = np.array([eff if t.name == er.lost else 1.0 for t in vessel.thrusters])
        label = episode_case_label(k, e.thruster, e.group, er.lost, eff)
        try:
            out[label] = capability(vessel, share, turning=turning)
        except CapabilityError:
            out[label] = None
    return out


def episode_case_label(k: int, thruster: str | None, group: str | None, lost: str, eff: float) -> str:
    """An episode's capability case: its thruster at its effectiveness, or, where isolation named only the group,
    the group with the member whose loss leaves the less (the one the case takes)."""
    if thruster is None:
        return f"episode {k}: {group} group at {eff:.0%} (as {lost}, the worse case)"
    return f"episode {k}: {lost} at {eff:.0%}"


def with_reserve(analysis: Analysis) -> tuple[Analysis, list[str]]:
    """The analysis with its reserve, and a warning where it cannot be computed (thrusters that cannot push every
    way, a log with no usable load)."""
    try:
        reserve = voyage_reserve(analysis)
    except CapabilityError as err:
        return analysis, [f"station-keeping reserve not computed: {err}"]
    if not np.isfinite(reserve.intact).any():
        return analysis, ["station-keeping reserve not computed: no stretch of the log outside its episodes has the "
                          "load estimated"]
    return replace(analysis, reserve=reserve), []
