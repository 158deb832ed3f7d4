"""The project's own DP vessel simulator: scenarios in TOML, closed-loop run, MCAP logs of either style."""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

from ..logio.writer import Attachment, McapContent, write_mcap
from ..model.vessel import Vessel, load_vessel
from ..resources import data_dir
from .run import SimResult, simulate_run
from .scenario import Failure, Scenario, load_scenario, parse_scenario
from .sensors import osc_series, vessel_series

__all__ = ["STYLES", "Failure", "Scenario", "SimResult", "load_scenario", "parse_scenario", "resolve_vessel",
           "simulate_run", "write_simulated_log"]

STYLES = {"osc": osc_series, "vessel": vessel_series}


def resolve_vessel(ref: str, relative_to: Path | None = None) -> tuple[Vessel, str]:
    """A vessel by shipped stem name ("osv83") or by path; returns it with its TOML text."""
    shipped = data_dir("pipelines") / "vessels" / f"{ref}.toml"
    if shipped.is_file():
        return load_vessel(shipped), shipped.read_text()
    path = Path(ref)
    if not path.is_absolute() and relative_to is not None:
        path = relative_to / path
    vessel = load_vessel(path)
    return vessel, path.read_text(encoding="utf-8")


def scenario_metadata(scenario: Scenario, style: str, text: str) -> dict[str, str]:
    """The `dpfdi.scenario` metadata record: what was simulated (values must be strings)."""
    return {
        "name": scenario.name,
        "style": style,
        "seed": str(scenario.seed),
        "duration_s": repr(scenario.duration_s),
        "vessel": scenario.vessel,
        "failures": json.dumps([asdict(f) for f in scenario.failures]),
        "wind": json.dumps({"speed_mps": scenario.wind_speed_mps, "from_deg": scenario.wind_from_deg,
                            "gust_intensity": scenario.gust_intensity}),
        "current": json.dumps({"speed_mps": scenario.current_speed_mps, "to_deg": scenario.current_to_deg}),
        "scenario_toml": text,
    }


def write_simulated_log(scenario: Scenario, text: str, vessel: Vessel, vessel_text: str, out: Path,
                        style: str = "osc") -> SimResult:
    """Simulate `scenario` and write its log; the vessel file travels with it as an attachment."""
    if style not in STYLES:
        raise ValueError(f"unknown style {style!r}; choose one of {sorted(STYLES)}")
    sim = simulate_run(scenario, vessel)
    series = STYLES[style](scenario, vessel, sim)
    metadata = {"dpfdi.scenario": scenario_metadata(scenario, style, text)}
    attachments = [Attachment("vessel.toml", "application/toml", vessel_text.encode(), scenario.start_ns)]
    write_mcap(out, McapContent(series=series, metadata=metadata, attachments=attachments))
    return sim
