"""Scoring analysis results against a simulator's truth: the metrics of the FDI benchmark.

Pure functions over summaries (contract section 3) and lists of true failures, so the benchmark, its
CI subset and the tests share one definition of "detected", "false alarm" and "right thruster".
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

MATCH_WINDOW_S = 300.0  # a detection up to this long after the onset counts for that failure
CONFIDENT = 0.8  # a wrong thruster stated with at least this probability is a confident error
END_NEAR_S = 120.0  # an episode that ends this close to its failure's recovery ended on time
JUDGEABLE_AFTER_S = 300.0  # log left after a recovery for an end to be judged: the default's end rule needs 90 s
# below the limit and then 90 s of the failure fitting no better, in windows 60 s long
DP_WARNING_M, DP_WARNING_DEG = 3.0, 3.0


@dataclass(frozen=True)
class TrueFailure:
    """A simulated failure; `effectiveness` is of the command (the failure times the thruster's true thrust
    factor). `load` is the failed thruster's mean |command| as a share of its rating over the span the benchmark
    states (its results files' `meta.load`; the 60 s after onset in files without it), `lost_force_n` that command
    times the share lost, `lost_share` the same as a share of all thrust in use, `load_after` the load over the 60 s
    after onset (None in files made before it was recorded)."""

    thruster: str
    group: str
    onset_s: float
    end_s: float | None
    effectiveness: float
    load: float | None = None
    lost_force_n: float | None = None
    lost_share: float | None = None
    from_start: bool = False  # the log begins with it: no onset to detect
    load_after: float | None = None


def fault_free_seconds(failures: Sequence[TrueFailure], duration_s: float, after_end_s: float = 60.0) -> float:
    """Time of a log outside every failure (onset to end plus `after_end_s`): where any alarm is a false one."""
    if duration_s <= 0:
        return 0.0
    t = np.linspace(0.0, duration_s, int(duration_s) + 1)
    busy = np.zeros(len(t), dtype=bool)
    for f in failures:
        end = np.inf if f.end_s is None else f.end_s + after_end_s
        busy |= (t >= f.onset_s) & (t <= end)
    return float(duration_s * (1.0 - busy.mean()))


@dataclass(frozen=True)
class CaseResult:
    """One log analysed by one method, matched against its truth."""

    case: str
    method: str
    condition: dict
    hours: float
    failures: tuple[TrueFailure, ...]
    matched: tuple[dict | None, ...]  # per true failure: the episode that detected it, or None
    false_alarms: int
    excursion_s: tuple[float | None, ...] = ()  # per failure: first 3 m / 3 deg excursion after onset
    repeats: int = 0  # episodes that reported a failure already matched, while it lasted
    fault_free_hours: float | None = None  # time outside every failure; None: the whole log if it has none
    error: str | None = None  # the analysis failed: counted as such, never as "no episodes"
    health: dict | None = None  # per thruster: {"estimate", "truth", "load"} of its mean effectiveness over the log
    transients: tuple[dict | None, ...] = ()  # per true failure: the shorter alarm (summary `transients`) matching it
    transient_alarms: int = 0  # shorter alarms no failure explains
    held_s: tuple[float | None, ...] = ()  # per failure: how long before onset the pose had been within 3 m / 3 deg
    # without a break (up to HELD_SPAN_S): an excursion after a long hold is the failure's, not the sea's


def during_failure(detected_at_s: float, failures: Sequence[TrueFailure]) -> bool:
    """Whether an alarm came while a failure was on (or within 60 s of its end): one that matched no failure is then
    the same failure seen again (a repeat), not a false alarm."""
    return any(f.onset_s <= detected_at_s <= (f.end_s if f.end_s is not None else np.inf) + 60.0 for f in failures)


def match(episodes: Sequence[dict], failures: Sequence[TrueFailure]) -> tuple[list[dict | None], int, int]:
    """Each failure takes the first unused episode detected within MATCH_WINDOW_S of its onset (and before
    its end); an episode left over while a failure lasts is a repeat (the same failure reported again), any
    other left over is a false alarm. Returns the matches, the false alarms and the repeats."""
    used: set[int] = set()
    out: list[dict | None] = []
    for f in failures:
        latest = f.onset_s + MATCH_WINDOW_S
        if f.end_s is not None:
            latest = min(latest, f.end_s)
        hit = next((i for i, e in enumerate(episodes)
                    if i not in used and f.onset_s <= e["detected_at_s"] <= latest), None)
        if hit is not None:
            used.add(hit)
        out.append(None if hit is None else episodes[hit])
    left = [e for i, e in enumerate(episodes) if i not in used]
    false = sum(1 for e in left if not during_failure(e["detected_at_s"], failures))
    return out, false, len(left) - false


@dataclass
class Metrics:
    """Aggregated over many cases of one method (and optionally one condition)."""

    method: str
    n_failures: int = 0
    detected: int = 0
    fault_free_hours: float = 0.0
    fault_free_alarms: int = 0
    repeats: int = 0
    delays: list[float] = field(default_factory=list)
    before_excursion: int = 0
    thruster_right: int = 0
    group_right: int = 0
    thruster_named: int = 0
    eff_errors: list[float] = field(default_factory=list)
    calibration: list[tuple[float, bool]] = field(default_factory=list)
    within_group: list[tuple[float, bool]] = field(default_factory=list)
    across_groups: list[tuple[float, bool]] = field(default_factory=list)
    confusion: dict[tuple[str, str], int] = field(default_factory=dict)
    errors: int = 0
    confident_wrong: int = 0
    onset_errors: list[float] = field(default_factory=list)
    onset_inside: list[bool] = field(default_factory=list)
    end_errors: list[float] = field(default_factory=list)  # s, |episode end - recovery|, recovered failures
    ended_near: list[bool] = field(default_factory=list)  # the episode ended within END_NEAR_S of the recovery
    ended_near_judgeable: list[bool] = field(default_factory=list)  # the same, JUDGEABLE_AFTER_S before the end
    held: list[bool] = field(default_factory=list)  # a permanent failure's episode lasted to the log's end

    def add(self, r: CaseResult) -> None:
        if r.error is not None:
            self.errors += 1
        ff = r.fault_free_hours if r.fault_free_hours is not None else (0.0 if r.failures else r.hours)
        self.fault_free_hours += ff
        self.fault_free_alarms += r.false_alarms
        self.repeats += r.repeats
        for k, (f, e) in enumerate(zip(r.failures, r.matched, strict=True)):
            if f.from_start:
                continue
            self.n_failures += 1
            if e is None:
                self.confusion[(f.thruster, "missed")] = self.confusion.get((f.thruster, "missed"), 0) + 1
                continue
            self.detected += 1
            delay = e["detected_at_s"] - f.onset_s
            self.delays.append(delay)
            exc = r.excursion_s[k] if k < len(r.excursion_s) else None
            if exc is None or e["detected_at_s"] <= exc:
                self.before_excursion += 1
            said = e["thruster"] or (f"{e['group']} (group)" if e["group"] else "undecided")
            self.confusion[(f.thruster, said)] = self.confusion.get((f.thruster, said), 0) + 1
            if e["thruster"] is not None:
                self.thruster_named += 1
                self.thruster_right += e["thruster"] == f.thruster
            probs = e["probabilities"]
            best = max(probs, key=probs.get) if probs else None
            if best is not None and best != f.thruster and probs[best] >= CONFIDENT:
                self.confident_wrong += 1
            self.group_right += e["group"] == f.group
            if e.get("effectiveness") is not None:
                self.eff_errors.append(abs(e["effectiveness"] - f.effectiveness))
            if "ended_at_s" in e:  # the DP warning, a detector that says nothing about ends, has no such key
                ended = e["ended_at_s"]
                if f.end_s is None:
                    self.held.append(ended is None)
                else:
                    if ended is not None:
                        self.end_errors.append(abs(ended - f.end_s))
                    near = ended is not None and abs(ended - f.end_s) <= END_NEAR_S
                    self.ended_near.append(near)
                    if r.hours * 3600.0 - f.end_s >= JUDGEABLE_AFTER_S:
                        self.ended_near_judgeable.append(near)
            if e.get("onset_s") is not None:
                lo, hi = e["onset_interval_s"]
                self.onset_errors.append(abs(e["onset_s"] - f.onset_s))
                self.onset_inside.append(lo <= f.onset_s <= hi)
            for name, p in probs.items():
                self.calibration.append((float(p), name == f.thruster))
            groups = e.get("groups") or {}
            if groups:
                members = [n for n, g in groups.items() if g == f.group]
                p_group = sum(probs[n] for n in members)
                if len(members) > 1 and p_group > 0:
                    self.within_group += [(probs[n] / p_group, n == f.thruster) for n in members]
                for g in dict.fromkeys(groups.values()):
                    self.across_groups.append((sum(probs[n] for n, gg in groups.items() if gg == g), g == f.group))

    def row(self) -> dict:
        d = np.asarray(self.delays)
        return {
            "method": self.method,
            "failures": self.n_failures,
            "detection_rate": self.detected / self.n_failures if self.n_failures else None,
            "false_alarms_per_hour": self.fault_free_alarms / self.fault_free_hours if self.fault_free_hours else None,
            "fault_free_hours": self.fault_free_hours,
            "repeats_per_failure": self.repeats / self.n_failures if self.n_failures else None,
            "delay_median_s": float(np.median(d)) if len(d) else None,
            "delay_p95_s": float(np.percentile(d, 95)) if len(d) else None,
            "before_dp_warning": self.before_excursion / self.detected if self.detected else None,
            "thruster_accuracy": self.thruster_right / self.detected if self.detected else None,
            "thruster_named": self.thruster_named / self.detected if self.detected else None,
            "named_right": self.thruster_right / self.thruster_named if self.thruster_named else None,
            "group_accuracy": self.group_right / self.detected if self.detected else None,
            "effectiveness_mae": float(np.mean(self.eff_errors)) if self.eff_errors else None,
            "brier": brier(self.calibration),
            "wrong_at_p08": self.confident_wrong,
            "onset_error_median_s": float(np.median(self.onset_errors)) if self.onset_errors else None,
            "onset_in_interval": float(np.mean(self.onset_inside)) if self.onset_inside else None,
            "recovery_end_error_median_s": float(np.median(self.end_errors)) if self.end_errors else None,
            "recovery_ended_within_120s": float(np.mean(self.ended_near)) if self.ended_near else None,
            "recoveries_judgeable": len(self.ended_near_judgeable),
            "judgeable_ended_within_120s": (float(np.mean(self.ended_near_judgeable)) if self.ended_near_judgeable
                                            else None),
            "permanent_one_episode": float(np.mean(self.held)) if self.held else None,
            "errors": self.errors,
        }


def brier(pairs: Sequence[tuple[float, bool]]) -> float | None:
    if not pairs:
        return None
    p = np.array([a for a, _ in pairs])
    y = np.array([b for _, b in pairs], dtype=float)
    return float(np.mean((p - y) ** 2))


def reliability(pairs: Sequence[tuple[float, bool]], bins: int = 5) -> list[dict]:
    """Calibration table: in each bin of stated probability, how often the thruster really was the one."""
    if not pairs:
        return []
    p = np.array([a for a, _ in pairs])
    y = np.array([b for _, b in pairs], dtype=float)
    edges = np.linspace(0.0, 1.0, bins + 1)
    which = np.clip(np.digitize(p, edges[1:-1]), 0, bins - 1)
    out = []
    for b in range(bins):
        m = which == b
        if m.any():
            out.append({"bin": f"{edges[b]:.1f}-{edges[b + 1]:.1f}", "n": int(m.sum()),
                        "stated": float(p[m].mean()), "observed": float(y[m].mean())})
    return out


HELD_SPAN_S = 600.0  # how far back `held_within` looks


def off_setpoint(eta: np.ndarray, setpoint: np.ndarray) -> np.ndarray:
    """Whether each pose is 3 m or 3 deg off its setpoint: what a DP position/heading warning would see."""
    dpos = np.hypot(eta[:, 0] - setpoint[:, 0], eta[:, 1] - setpoint[:, 1])
    dpsi = np.rad2deg(np.abs(np.angle(np.exp(1j * (eta[:, 2] - setpoint[:, 2])))))
    return (dpos > DP_WARNING_M) | (dpsi > DP_WARNING_DEG)


def held_within(t: np.ndarray, eta: np.ndarray, setpoint: np.ndarray, before_s: float,
                span_s: float = HELD_SPAN_S) -> float:
    """Seconds before `before_s` (up to `span_s`) that the pose had stayed within 3 m / 3 deg of its setpoint."""
    back = (t >= before_s - span_s) & (t < before_s)
    off = np.flatnonzero(back & off_setpoint(eta, setpoint))
    if not len(off):
        return float(min(span_s, before_s - t[0])) if back.any() else 0.0
    return float(before_s - t[off[-1]])


def first_excursion(t: np.ndarray, eta: np.ndarray, setpoint: np.ndarray, after_s: float) -> float | None:
    """First time after `after_s` that the measured pose is 3 m or 3 deg off its setpoint: what a DP
    position/heading warning would see."""
    hit = np.flatnonzero((t >= after_s) & off_setpoint(eta, setpoint))
    return float(t[hit[0]]) if len(hit) else None
