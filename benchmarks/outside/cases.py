"""The outside subsets: seeded weather from Hs 1 to 5 m (CSAD; Gunnerus to 3 m), failures with onsets
anywhere, fault-free logs.

A case is a JSON-able document; `write_case` simulates it and writes its log. The weather of a case follows its sea:
wind speed from a fully developed sea (Hs = 0.21 U^2 / g, +-15 %), Tp from 4.8 sqrt(Hs) to 2 s more, the vessel
heading within 40 deg of the waves as a DP operator would set it, wind within 15 deg of the waves, a weak current
(MCSimPython's hulls take current through their linear damping, which overstates its load: 0.06 m/s on CSAD's beam
is about 1.7 MN).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .hulls import HULLS

DURATION_S = 3600.0
FAULT_FREE_S = 7200.0
SEVERITIES = {"total": 0.0, "loss50": 0.5}
# the seas each works in: Gunnerus (36 m) could not hold station at Hs 4 in a trial
HS_RANGE = {"csad": (1.0, 5.0), "gunnerus": (1.0, 3.0)}
CURRENT_MAX = {"csad": 0.06, "gunnerus": 0.3}


def weather(rng, hull: str) -> dict:
    """One draw of sea, wind, current and heading (deg, NED, clockwise from north)."""
    hs = float(rng.uniform(*HS_RANGE[hull]))
    heading = float(rng.uniform(0.0, 360.0))
    waves_from = heading + float(rng.uniform(-40.0, 40.0))
    return {"hs_m": round(hs, 2), "tp_s": round(float(4.8 * np.sqrt(hs) + rng.uniform(0.0, 2.0)), 2),
            "wave_to_deg": round((waves_from + 180.0) % 360.0, 1),
            "wind_mps": round(float(np.sqrt(hs * 9.81 / 0.21) * rng.uniform(0.85, 1.15)), 2),
            "wind_from_deg": round((waves_from + float(rng.uniform(-15.0, 15.0))) % 360.0, 1),
            "current_mps": round(float(rng.uniform(0.0, CURRENT_MAX[hull])), 3),
            "current_to_deg": round((waves_from + 180.0 + float(rng.uniform(-20.0, 20.0))) % 360.0, 1),
            "heading_deg": round(heading % 360.0, 1)}


def _doc(name: str, hull: str, seed: int, duration: float, failures: list[dict], rng) -> dict:
    n = len(HULLS[hull].thrusters)
    return {"outside": True, "name": name, "hull": hull, "seed": seed, "duration_s": duration,
            **weather(rng, hull), "second_order": True,
            "thrust_factors": [round(float(x), 3) for x in rng.uniform(0.95, 1.05, n)],
            "log_velocity": bool(rng.random() < 0.5), "failures": failures}


def failure_docs(hull: str, seeds) -> list[dict]:
    out = []
    for seed in seeds:
        for th in HULLS[hull].thrusters:
            for sev, eff in SEVERITIES.items():
                name = f"outside-{hull}-{th.name}-{sev}-s{seed}"
                rng = np.random.default_rng([seed, 31, len(name), sum(map(ord, name))])
                onset = round(float(rng.uniform(120.0, DURATION_S - 300.0)), 1)
                fail = {"thruster": th.name, "onset_s": onset, "effectiveness": eff}
                if rng.random() < 1 / 3 and onset + 900.0 < DURATION_S - 300.0:
                    fail["end_s"] = round(onset + float(rng.uniform(300.0, 900.0)), 1)
                out.append(_doc(name, hull, int(rng.integers(1, 2**31)), DURATION_S, [fail], rng))
    return out


def fault_free_docs(hull: str, seeds, per_seed: int) -> list[dict]:
    out = []
    for seed in seeds:
        for i in range(per_seed):
            name = f"outside-{hull}-faultfree{i}-s{seed}"
            rng = np.random.default_rng([seed, 97, i, sum(map(ord, name))])
            out.append(_doc(name, hull, int(rng.integers(1, 2**31)), FAULT_FREE_S, [], rng))
    return out


def subset_docs(seeds) -> list[dict]:
    """Both hulls: every thruster x {total, 50 %} per seed; 8 h (CSAD) and 4 h (Gunnerus) fault-free per seed."""
    return (failure_docs("csad", seeds) + fault_free_docs("csad", seeds, 4)
            + failure_docs("gunnerus", seeds) + fault_free_docs("gunnerus", seeds, 2))


def write_case(doc: dict, path: Path):
    """Simulate the case and write its log; returns the run (truth on the simulation grid)."""
    from .log import write_log
    from .sim import Sea, Weather, simulate

    hull = HULLS[doc["hull"]]
    w = Weather(Sea(doc["hs_m"], doc["tp_s"], doc["wave_to_deg"]), doc["wind_mps"], doc["wind_from_deg"],
                doc["current_mps"], doc["current_to_deg"], doc.get("second_order", True))
    run = simulate(hull, w, doc["failures"], doc["duration_s"], doc["seed"], doc["heading_deg"],
                   np.asarray(doc["thrust_factors"]))
    write_log(path, hull, run, doc)
    return run
