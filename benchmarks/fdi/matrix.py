"""The FDI benchmark's scenario matrix: seeded, regenerable, each case with its truth.

A case is a scenario document (as in `pipelines/scenarios/*.toml`) plus the vessel it runs on.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from dpfdi_batch.simulator.month import truth_mismatch

FAILURE_DURATION_S = 2700.0
ONSET_S = 1500.0
SEVERITIES = {"total": 0.0, "loss50": 0.5, "loss30": 0.7}  # effectiveness left
WINDS = (5.0, 10.0, 15.0)
SEAS = {"calm": {"current": 0.0, "waves": 0.0}, "current": {"current": 0.5, "waves": 0.3}}
DIRECTIONS = (30.0, 60.0, 90.0, 120.0, 150.0)
# True wind coefficients of the simulated vessel (Blendermann's parameters), 10 to 30 % off the offshore-supply
# row that the wind fit takes as its prior: a real vessel is never exactly its table row.
WIND_TRUTHS = (
    {"cdt": 0.78, "cdl_af_bow": 0.45, "cdl_af_stern": 0.70, "delta": 0.65, "sl_over_loa": 0.08},
    {"cdt": 1.02, "cdl_af_bow": 0.65, "cdl_af_stern": 0.92, "delta": 0.45, "sl_over_loa": 0.02},
    {"cdt": 0.85, "cdl_af_bow": 0.70, "cdl_af_stern": 0.75, "delta": 0.70, "sl_over_loa": 0.06},
)


@dataclass(frozen=True)
class Case:
    name: str
    vessel: str
    doc: dict
    condition: dict


def _doc(name, seed, duration, wind, direction, sea, vessel="osv83", failures=()):
    s = SEAS[sea]
    return {
        "scenario": {"name": name, "duration_s": duration, "seed": seed, "vessel": vessel},
        "wind": {"speed_mps": wind, "from_deg": direction},
        "wind_coefficients": dict(WIND_TRUTHS[seed % len(WIND_TRUTHS)]),
        "current": {"speed_mps": s["current"], "to_deg": direction + 210.0},
        "waves": {"amplitude_m": s["waves"], "yaw_amplitude_deg": s["waves"]},
        "failures": [dict(f) for f in failures],
    }


def _direction(seed: int, thruster: str) -> float:
    """Wind direction for a case: varied with the seed, head-on-ish for mains so that they carry load."""
    d = DIRECTIONS[seed % len(DIRECTIONS)]
    return 20.0 + (seed % 3) * 10.0 if thruster.startswith("main") else d


def failure_cases(thrusters, seeds, winds=WINDS, seas=tuple(SEAS), severities=tuple(SEVERITIES), vessel="osv83"):
    out = []
    for th, sev, wind, sea, seed in itertools.product(thrusters, severities, winds, seas, seeds):
        name = f"{vessel}-{th}-{sev}-w{wind:g}-{sea}-s{seed}"
        fail = {"thruster": th, "onset_s": ONSET_S, "effectiveness": SEVERITIES[sev]}
        doc = _doc(name, 1000 + seed * 7919 + hash_small(name), FAILURE_DURATION_S, wind, _direction(seed, th), sea,
                   vessel, [fail])
        out.append(Case(name, vessel, doc, {"thruster": th, "severity": sev, "wind": wind, "sea": sea,
                                            "vessel": vessel, "kind": "single"}))
    return out


def fault_free_cases(hours, seeds, winds=WINDS, seas=tuple(SEAS), vessel="osv83"):
    out = []
    for wind, sea, seed in itertools.product(winds, seas, seeds):
        name = f"{vessel}-faultfree-w{wind:g}-{sea}-s{seed}"
        doc = _doc(name, 5000 + seed * 104729 + hash_small(name), hours * 3600.0, wind,
                   DIRECTIONS[seed % len(DIRECTIONS)], sea, vessel)
        out.append(Case(name, vessel, doc, {"wind": wind, "sea": sea, "vessel": vessel, "kind": "fault_free"}))
    return out


def two_episode_cases(pairs, winds, seeds, sea="calm"):
    out = []
    for (a, b), wind, seed in itertools.product(pairs, winds, seeds):
        name = f"osv83-two-{a}-{b}-w{wind:g}-{sea}-s{seed}"
        fails = [{"thruster": a, "onset_s": ONSET_S, "effectiveness": 0.0, "end_s": ONSET_S + 500.0},
                 {"thruster": b, "onset_s": ONSET_S + 1000.0, "effectiveness": 0.0}]
        doc = _doc(name, 9000 + seed + hash_small(name), ONSET_S + 2000.0, wind, _direction(seed, a), sea, "osv83",
                   fails)
        out.append(Case(name, "osv83", doc, {"thruster": a, "severity": "total", "wind": wind, "sea": sea,
                                             "vessel": "osv83", "kind": "two_episodes"}))
    return out


def sequential_cases(pairs, winds, seas, seeds):
    """A second thruster fails while the first is still down (no recovery in between)."""
    out = []
    for (a, b), wind, sea, seed in itertools.product(pairs, winds, seas, seeds):
        name = f"osv83-seq-{a}-{b}-w{wind:g}-{sea}-s{seed}"
        fails = [{"thruster": a, "onset_s": ONSET_S, "effectiveness": 0.0},
                 {"thruster": b, "onset_s": ONSET_S + 700.0, "effectiveness": 0.0}]
        doc = _doc(name, 12000 + seed + hash_small(name), ONSET_S + 1500.0, wind, 70.0, sea, "osv83", fails)
        out.append(Case(name, "osv83", doc, {"thruster": a, "severity": "total", "wind": wind, "sea": sea,
                                             "vessel": "osv83", "kind": "sequential"}))
    return out


ANYWHERE_DURATION_S = 3600.0
ONSET_EARLIEST_S, ONSET_LATEST_BEFORE_END_S = 120.0, 300.0
WARMUP_S = 300.0


def _wind_direction(rng, thruster: str) -> float:
    """Wind direction of a failure scenario: one of DIRECTIONS, or drawn from 10 to 40 deg where a main propeller
    fails (one draw of `rng` either way, so every case keeps its numbers)."""
    return float(rng.choice(DIRECTIONS)) if not thruster.startswith("main") else float(rng.uniform(10.0, 40.0))


def _as_logged(doc: dict, rng, vessel: str) -> dict:
    """A scenario as the issue-11 matrix runs it: DP settled when the log starts (a 300 s warm-up not written, as a
    logger would), a hull and controller that do not match the vessel file, and the PSV-5's forward azimuth turning
    where the allocation wants it, the log saying where."""
    doc["scenario"]["warmup_s"] = WARMUP_S
    doc["truth"] = truth_mismatch(rng, len(PSV if vessel == "psv5" else OSV))
    if vessel == "psv5":
        doc["dp"] = {"azimuths": "turning"}
    return doc


def anywhere_cases(thrusters, seeds, winds, seas, severities, vessel="osv83", duration=ANYWHERE_DURATION_S):
    """Failures with onsets drawn uniformly over the log (120 s after its start to 300 s before its end), one in
    three recovering after 300 to 900 s, on a hull and controller that do not match the vessel file."""
    out = []
    for th, sev, wind, sea, seed in itertools.product(thrusters, severities, winds, seas, seeds):
        name = f"{vessel}-any-{th}-{sev}-w{wind:g}-{sea}-s{seed}"
        rng = np.random.default_rng(20_000 + seed * 7919 + hash_small(name))
        onset = round(float(rng.uniform(ONSET_EARLIEST_S, duration - ONSET_LATEST_BEFORE_END_S)), 1)
        fail = {"thruster": th, "onset_s": onset, "effectiveness": SEVERITIES[sev]}
        if rng.uniform() < 1 / 3:
            fail["end_s"] = round(min(duration - 120.0, onset + float(rng.uniform(300.0, 900.0))), 1)
        direction = _wind_direction(rng, th)
        doc = _as_logged(_doc(name, int(rng.integers(1, 2**31)), duration, wind, direction, sea, vessel, [fail]),
                         rng, vessel)
        out.append(Case(name, vessel, doc, {"thruster": th, "severity": sev, "wind": wind, "sea": sea,
                                            "vessel": vessel, "kind": "anywhere"}))
    return out


TRIP_S = (60.0, 240.0)  # how long a tripped thruster stays down before it is back: under the default's least
# episode length (240 s), so that what the nightly run lists as shorter alarms is measured


def trip_length_bin(length_s: float) -> str:
    lo = 60.0 * int(length_s // 60.0)
    return f"{lo:.0f}-{lo + 60.0:.0f} s"


def trip_cases(thrusters, seeds, winds, seas, vessel="osv83", duration=ANYWHERE_DURATION_S):
    """A thruster that trips and is back after 60 to 240 s (a total loss, onsets drawn as for `anywhere_cases`, the
    last 600 s of the log left for it to end)."""
    out = []
    for th, wind, sea, seed in itertools.product(thrusters, winds, seas, seeds):
        name = f"{vessel}-trip-{th}-w{wind:g}-{sea}-s{seed}"
        rng = np.random.default_rng(60_000 + seed * 7919 + hash_small(name))
        onset = round(float(rng.uniform(ONSET_EARLIEST_S, duration - 600.0)), 1)
        length = float(rng.uniform(*TRIP_S))
        fail = {"thruster": th, "onset_s": onset, "effectiveness": 0.0, "end_s": round(onset + length, 1)}
        direction = _wind_direction(rng, th)
        doc = _as_logged(_doc(name, int(rng.integers(1, 2**31)), duration, wind, direction, sea, vessel, [fail]),
                         rng, vessel)
        out.append(Case(name, vessel, doc, {"thruster": th, "severity": "total", "wind": wind, "sea": sea,
                                            "vessel": vessel, "kind": "trip", "trip": trip_length_bin(length)}))
    return out


def predegraded_cases(thrusters, seeds, wind=12.0, sea="current", effectiveness=0.5, duration=ANYWHERE_DURATION_S):
    """Logs that begin with a thruster already delivering only part of its command."""
    out = []
    for th, seed in itertools.product(thrusters, seeds):
        name = f"osv83-predegraded-{th}-w{wind:g}-{sea}-s{seed}"
        rng = np.random.default_rng(30_000 + seed * 7919 + hash_small(name))
        direction = _wind_direction(rng, th)
        doc = _as_logged(_doc(name, int(rng.integers(1, 2**31)), duration, wind, direction, sea, "osv83",
                              [{"thruster": th, "onset_s": 0.0, "effectiveness": effectiveness}]), rng, "osv83")
        out.append(Case(name, "osv83", doc, {"thruster": th, "severity": f"from start {effectiveness:g}",
                                             "wind": wind, "sea": sea, "vessel": "osv83", "kind": "predegraded"}))
    return out


def mismatched_fault_free(hours, seeds, conditions, vessel="osv83"):
    """Fault-free logs on a mismatched hull and controller; `conditions` are (wind m/s, sea) pairs."""
    out = []
    for (wind, sea), seed in itertools.product(conditions, seeds):
        name = f"{vessel}-any-faultfree-w{wind:g}-{sea}-s{seed}"
        rng = np.random.default_rng(40_000 + seed * 104729 + hash_small(name))
        doc = _as_logged(_doc(name, int(rng.integers(1, 2**31)), hours * 3600.0, wind, float(rng.choice(DIRECTIONS)),
                              sea, vessel), rng, vessel)
        out.append(Case(name, vessel, doc, {"wind": wind, "sea": sea, "vessel": vessel, "kind": "fault_free"}))
    return out


TUNING_SEEDS, REPORTING_SEEDS, FRESH_SEEDS = (1, 2), (3, 4), (5, 6)
UNSEEN_SEEDS = {"unseen": (7, 8), "unseen2": (9, 10)}  # failures only: checks of a choice whose first trials the
# reporting seeds, and then seeds 7 and 8, had already seen
ALL_WEATHER = ((10.0, "calm"), (15.0, "calm"), (10.0, "current"), (15.0, "current"))


def anywhere(seeds, fault_free_hours: float, fault_free_seeds: int = 1) -> list[Case]:
    """The matrix of issue 11: onsets anywhere, logs degraded from the start, mismatched hulls, fault-free days
    (`fault_free_hours` in each weather of ALL_WEATHER on each of the first `fault_free_seeds` seeds, for each
    vessel; the PSV-5's since 2026-12-15)."""
    return (anywhere_cases(OSV, seeds, (10.0, 15.0), tuple(SEAS), tuple(SEVERITIES))
            + anywhere_cases(PSV, seeds, (12.0,), tuple(SEAS), ("total", "loss50"), vessel="psv5")
            + predegraded_cases(("bow1", "stern2", "main_port"), seeds)
            + mismatched_fault_free(fault_free_hours, seeds[:fault_free_seeds], ALL_WEATHER)
            + mismatched_fault_free(fault_free_hours, seeds[:fault_free_seeds], ALL_WEATHER, vessel="psv5"))


DEPARTURE_RANGES = ((0.05, 0.10), (0.05, 0.15), (0.01, 0.03))  # |a|, |b|, |c| of Scenario.wind_departure


def departed(cases: list[Case]) -> list[Case]:
    """The cases on vessels whose true wind curves depart from Blendermann's form by a seeded smooth amount (either
    sign), so that a fit of his form is not handed the truth's shape; names end in `-shape`."""
    out = []
    for c in cases:
        name = f"{c.name}-shape"
        rng = np.random.default_rng(50_000 + hash_small(name))
        departure = [round(float(rng.choice([-1.0, 1.0]) * rng.uniform(lo, hi)), 4) for lo, hi in DEPARTURE_RANGES]
        doc = {**c.doc, "scenario": {**c.doc["scenario"], "name": name},
               "wind_coefficients": {**c.doc["wind_coefficients"], "departure": departure}}
        out.append(Case(name, c.vessel, doc, {**c.condition, "wind shape": "departed"}))
    return out


def without_wave_drift(cases: list[Case]) -> list[Case]:
    """The cases with the simulator's slowly varying wave-drift force set to nothing, every other draw the same (the
    drift is drawn and then scaled by its standard deviation): an ablation of the benchmark, to show what that force
    costs; names end in `-nodrift`."""
    out = []
    for c in cases:
        name = f"{c.name}-nodrift"
        doc = {**c.doc, "scenario": {**c.doc["scenario"], "name": name},
               "waves": {**c.doc.get("waves", {}), "drift_force_std_n": [0.0, 0.0, 0.0]}}
        out.append(Case(name, c.vessel, doc, {**c.condition, "wave drift": "none"}))
    return out


SEA_HS_M = (1.0, 4.0)  # tune-seas: significant wave heights drawn from this range


def with_seas(cases: list[Case]) -> list[Case]:
    """The cases in a JONSWAP sea whose slow wave drift grows with it (Scenario.sea_hs_m: Newman's approximation
    from a drift-coefficient curve of the hull's size), Hs drawn from SEA_HS_M, the waves from within 20 deg of the
    wind, their wave-frequency motion in the measured pose 5 % of Hs; names end in `-seas`."""
    out = []
    for c in cases:
        name = f"{c.name}-seas"
        rng = np.random.default_rng(70_000 + hash_small(name))
        hs = round(float(rng.uniform(*SEA_HS_M)), 2)
        tp = round(float(4.8 * np.sqrt(hs) + rng.uniform(0.0, 2.0)), 2)
        waves = {**c.doc.get("waves", {}), "hs_m": hs, "tp_s": tp,
                 "from_deg": round(c.doc["wind"]["from_deg"] + float(rng.uniform(-20.0, 20.0)), 1),
                 "amplitude_m": round(0.05 * hs, 3), "period_s": tp, "yaw_amplitude_deg": round(0.1 * hs, 2)}
        doc = {**c.doc, "scenario": {**c.doc["scenario"], "name": name}, "waves": waves}
        out.append(Case(name, c.vessel, doc, {**c.condition, "sea": hs_bin(hs)}))
    return out


def hash_small(text: str) -> int:
    """A stable small integer from a name (Python's hash() is salted per process)."""
    return sum((i + 1) * ord(c) for i, c in enumerate(text)) % 100_000


OSV = ("bow1", "bow2", "stern1", "stern2", "main_port", "main_stbd")
PSV = ("bow", "azi_fwd", "stern", "main_port", "main_stbd")


OUTSIDE_TUNING_SEEDS = (1, 2)


def hs_bin(hs: float) -> str:
    lo = int(np.floor(hs))
    return f"Hs {lo}-{lo + 1} m"


def outside(seeds) -> list[Case]:
    """The outside subsets (benchmarks/outside): MCSimPython hulls in seas of Hs 1 to 5 m."""
    from benchmarks.outside.cases import subset_docs

    out = []
    for d in subset_docs(seeds):
        f = d["failures"][0] if d["failures"] else None
        cond = {"sea": hs_bin(d["hs_m"]), "wind": round(d["wind_mps"]), "vessel": d["hull"],
                "kind": "single" if f else "fault_free"}
        if f:
            cond |= {"thruster": f["thruster"], "severity": "total" if f["effectiveness"] == 0.0 else "loss50"}
        out.append(Case(d["name"], d["hull"], d, cond))
    return out


def matrix(subset: str) -> list[Case]:
    if subset == "ci":
        return (failure_cases(("bow1", "stern2", "main_port"), (1,), winds=(15.0,), seas=("calm",),
                              severities=("total", "loss50"))
                + fault_free_cases(0.75, (1,), winds=(10.0,), seas=("calm", "current")))
    if subset == "full":
        return (failure_cases(OSV, (1, 2))
                + fault_free_cases(4.0, (1,))
                + two_episode_cases((("bow1", "bow2"), ("main_port", "main_stbd"), ("stern1", "stern2")),
                                    (10.0, 15.0), (1,))
                + sequential_cases((("bow1", "stern2"), ("stern1", "bow2")), (10.0, 15.0), tuple(SEAS), (1,))
                + failure_cases(PSV, (1,), winds=(10.0, 15.0), seas=("calm",), severities=("total", "loss50"),
                                vessel="psv5")
                + fault_free_cases(2.0, (1,), winds=(10.0,), seas=("calm", "current"), vessel="psv5"))
    if subset == "holdout":  # seeds the full matrix never uses: to check settings chosen on it
        return failure_cases(OSV, (3,)) + fault_free_cases(4.0, (2,))
    if subset == "long":  # whole days without a failure: false alarms over a nightly log's length
        return fault_free_cases(24.0, (3,), winds=(15.0,), seas=("calm", "current"))
    if subset == "tune":  # onsets anywhere, on the seeds parameters may be chosen on; 48 h of fault-free logs
        return anywhere(TUNING_SEEDS, 6.0, fault_free_seeds=2)
    if subset == "tune-nodrift":  # the tuning seeds without the wave-drift force: what it costs (an ablation)
        return without_wave_drift(anywhere(TUNING_SEEDS, 6.0, fault_free_seeds=2))
    if subset == "shapes":  # tuning seeds on true wind curves of another shape than Blendermann's
        return departed(anywhere_cases(("bow1", "stern2", "main_port"), TUNING_SEEDS, (10.0, 15.0), tuple(SEAS),
                                       ("total", "loss50"))
                        + mismatched_fault_free(6.0, TUNING_SEEDS[:1], ALL_WEATHER))
    if subset == "fresh":  # fault-free logs on seeds no parameter was chosen on and no report looked at, both vessels
        return (mismatched_fault_free(6.0, FRESH_SEEDS, ALL_WEATHER)
                + mismatched_fault_free(6.0, FRESH_SEEDS, ALL_WEATHER, vessel="psv5"))
    if subset == "trips":  # thrusters back within four minutes, on the fresh seeds: what the least length costs
        return (trip_cases(OSV, FRESH_SEEDS, (10.0, 15.0), tuple(SEAS))
                + trip_cases(PSV, FRESH_SEEDS, (12.0,), tuple(SEAS), vessel="psv5"))
    if subset == "report":  # the same on seeds no parameter was chosen on, with 48 h of fault-free logs
        return anywhere(REPORTING_SEEDS, 12.0)
    if subset in UNSEEN_SEEDS:  # the failures of `report` on two seeds no report had looked at, no fault-free logs:
        # for a choice that leaves detection as it is (where the false alarms are those of the runs before)
        seeds = UNSEEN_SEEDS[subset]
        return (anywhere_cases(OSV, seeds, (10.0, 15.0), tuple(SEAS), tuple(SEVERITIES))
                + anywhere_cases(PSV, seeds, (12.0,), tuple(SEAS), ("total", "loss50"), vessel="psv5")
                + predegraded_cases(("bow1", "stern2", "main_port"), seeds))
    if subset == "tune-seas":  # the project's simulator in seas of Hs 1 to 4 m (slow drift growing with the sea)
        weather = ((12.0, "calm"), (15.0, "calm"))
        return with_seas(anywhere_cases(OSV, TUNING_SEEDS, (12.0,), ("calm",), ("total", "loss50"))
                         + anywhere_cases(PSV, TUNING_SEEDS, (12.0,), ("calm",), ("total", "loss50"), vessel="psv5")
                         + mismatched_fault_free(3.0, TUNING_SEEDS, weather)
                         + mismatched_fault_free(3.0, TUNING_SEEDS, weather, vessel="psv5"))
    if subset == "outside-tune":  # outside physics on the seeds choices are made on
        return outside(OUTSIDE_TUNING_SEEDS)
    if subset in OUTSIDE_REPORTING:  # ...on seeds drawn once after a round's choices (benchmarks/sealed.py): one
        from benchmarks.sealed import seeds  # set per round, so a round's choices never saw its seeds

        return outside(seeds(subset))
    if subset in CALM_REPORTING:  # `report`'s matrix on seeds drawn once after a round's choices, sealed likewise
        from benchmarks.sealed import seeds

        return anywhere(seeds(subset), 12.0)
    raise ValueError(f"unknown subset {subset!r}: {', '.join(SUBSETS)}")


def matrix_case(subset: str, name: str) -> Case:
    """The case of that name in a subset (what a test or probe of one log starts from)."""
    for c in matrix(subset):
        if c.name == name:
            return c
    raise ValueError(f"no case {name!r} in subset {subset!r}")


# sealed sets of outside physics, a round each
OUTSIDE_REPORTING = ("outside-report", "outside-report2", "outside-report3", "outside-report4")
# sealed sets of the project simulator's calm-water matrix (`report`'s), a round each
CALM_REPORTING = ("calm-report", "calm-report2")
SUBSETS = ("ci", "full", "holdout", "long", "tune", "tune-nodrift", "shapes", "report", "fresh", "trips", *UNSEEN_SEEDS,
           "tune-seas", "outside-tune", *OUTSIDE_REPORTING, *CALM_REPORTING)
