"""The outside sample logs in `sample_logs/outside/`: short logs of the outside simulator that the tests read, so
that the test suite needs neither MCSimPython nor minutes of simulation.

    python -m benchmarks.outside.samples      # needs the bench extra; rewrites sample_logs/outside/*.mcap

- `csad_hs4_fault_free`: CSAD in Hs 4.7 m head seas, 15 m/s wind, 20 minutes, no failure (the surge wave drift's
  standard deviation is several hundred kN there). No episode may be raised on it.
- `gunnerus_azi_port_total`: Gunnerus in Hs 1.8 m, its port azimuth lost at 600 s for good; the vessel goes more
  than 3 m off station. An episode, never only a shorter alarm.
"""

from __future__ import annotations

from pathlib import Path

from .cases import write_case

OUT = Path(__file__).resolve().parents[2] / "sample_logs" / "outside"

SAMPLES = (
    {"outside": True, "name": "csad_hs4_fault_free", "hull": "csad", "seed": 1945941434, "duration_s": 1200.0,
     "hs_m": 4.68, "tp_s": 10.43, "wave_to_deg": 198.3, "wind_mps": 14.67, "wind_from_deg": 10.8,
     "current_mps": 0.049, "current_to_deg": 204.8, "heading_deg": 344.5, "second_order": True,
     "thrust_factors": [1.02, 0.97, 1.01, 0.98, 1.03, 0.99], "log_velocity": True, "failures": []},
    {"outside": True, "name": "gunnerus_azi_port_total", "hull": "gunnerus", "seed": 560562693, "duration_s": 1500.0,
     "hs_m": 1.78, "tp_s": 8.36, "wave_to_deg": 46.6, "wind_mps": 9.81, "wind_from_deg": 219.3,
     "current_mps": 0.234, "current_to_deg": 39.8, "heading_deg": 207.1, "second_order": True,
     "thrust_factors": [1.0, 0.98, 1.02], "log_velocity": False,
     "failures": [{"thruster": "azi_port", "onset_s": 600.0, "effectiveness": 0.0}]},
)


def main() -> int:
    for doc in SAMPLES:
        path = OUT / f"{doc['name']}.mcap"
        write_case(doc, path)
        print(path, f"{path.stat().st_size / 1e6:.2f} MB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
