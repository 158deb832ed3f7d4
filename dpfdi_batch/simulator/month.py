"""A month of nightly DP logs of one vessel: the same hull (off its vessel file by a seeded 3 to 10 %), weather
drawn anew each night, and one thruster fouling linearly from `start` to `end` effectiveness over the voyages.
The known answer for fleet health trending, as the scenarios are for detection."""

from __future__ import annotations

import numpy as np

DAY_NS = 86_400 * 10**9
FIRST_NIGHT_NS = 1_780_000_000 * 10**9  # 2026-05-28 20:26:40 UTC
WIND_COEFFICIENTS = {"cdt": 0.85, "cdl_af_bow": 0.70, "cdl_af_stern": 0.75, "delta": 0.70, "sl_over_loa": 0.06}
MISMATCH_RANGE = (0.03, 0.10)  # the simulated hull's M, D, areas and thrusts are off the vessel file by this much


def truth_mismatch(rng: np.random.Generator, n_thrusters: int) -> dict:
    """The `[truth]` section: M, D, wind areas and each thruster's delivered thrust off the vessel file by a
    seeded 3 to 10 % (either sign), and a DP controller whose wind feed-forward uses the table row, not the truth."""
    def factor(size=None):
        return 1.0 + rng.choice([-1.0, 1.0], size) * rng.uniform(*MISMATCH_RANGE, size)

    return {"mass_factor": round(float(factor()), 4), "damping_factor": round(float(factor()), 4),
            "wind_area_factor": round(float(factor()), 4),
            "thrust_factors": [round(float(f), 4) for f in factor(n_thrusters)], "feedforward": "table"}


def month_scenarios(seed: int, voyages: int = 30, hours: float = 1.0, thruster: str | None = "bow1",
                    start: float = 1.0, end: float = 0.7, vessel: str = "osv83", n_thrusters: int = 6) -> list[dict]:
    """Scenario documents of `voyages` nights, one day apart. The weather of night k depends on `seed` and k only,
    so a month with fouling and one without (`thruster=None`) differ only by the fouling."""
    rng = np.random.default_rng(seed)
    truth = truth_mismatch(rng, n_thrusters)
    docs = []
    for k in range(voyages):
        night = np.random.default_rng([seed, k])
        heading = float(night.uniform(0.0, 360.0))
        eff = start + (end - start) * k / max(1, voyages - 1)
        docs.append({
            "scenario": {"name": f"night{k:02d}", "duration_s": hours * 3600.0, "seed": int(night.integers(1, 2**31)),
                         "vessel": vessel, "start_ns": FIRST_NIGHT_NS + k * DAY_NS, "initial_psi_deg": heading,
                         "warmup_s": 300.0},
            # DP heads roughly into the weather: the wind within 50 deg of the bow, wandering through the night
            "wind": {"speed_mps": float(night.uniform(7.0, 14.0)), "from_deg": heading + float(night.uniform(-50, 50)),
                     "wander_deg": 15.0},
            "wind_coefficients": dict(WIND_COEFFICIENTS),
            "current": {"speed_mps": float(night.uniform(0.0, 0.5)), "to_deg": float(night.uniform(0.0, 360.0))},
            "waves": {"amplitude_m": 0.3, "yaw_amplitude_deg": 0.3},
            "truth": truth,
            "failures": [] if thruster is None or eff >= 1.0 else
            [{"thruster": thruster, "onset_s": 0.0, "effectiveness": round(eff, 4)}],
        })
    return docs
