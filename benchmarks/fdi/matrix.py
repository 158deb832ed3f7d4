"""The FDI benchmark's scenario matrix: seeded, regenerable, each case with its truth.

A case is a scenario document (as in `pipelines/scenarios/*.toml`) plus the vessel it runs on.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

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


def hash_small(text: str) -> int:
    """A stable small integer from a name (Python's hash() is salted per process)."""
    return sum((i + 1) * ord(c) for i, c in enumerate(text)) % 100_000


OSV = ("bow1", "bow2", "stern1", "stern2", "main_port", "main_stbd")
PSV = ("bow", "azi_fwd", "stern", "main_port", "main_stbd")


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
    raise ValueError(f"unknown subset {subset!r}: ci, full, holdout or long")
