"""Shared fixtures: the shipped sample logs and vessel, and small simulated logs made on the fly."""

from __future__ import annotations

import os
import tomllib
from pathlib import Path

import pytest

from dpfdi_batch.resources import default_vessel_path
from dpfdi_batch.simulator import parse_scenario, resolve_vessel, write_simulated_log
from dpfdi_batch.simulator.samples import SAMPLES
from dpfdi_batch.vessel import load_vessel

ROOT = Path(__file__).resolve().parent.parent
SAMPLE_DIR = ROOT / "sample_logs"
# the team's shared folder (contract, checker): beside the clone, or wherever DPFDI_SHARED points
SHARED = Path(os.environ.get("DPFDI_SHARED", ROOT.parent / "shared"))


@pytest.fixture(scope="session")
def vessel():
    return load_vessel(default_vessel_path())


def sample_path(stem: str) -> Path:
    return SAMPLE_DIR / f"{stem}.mcap"


def scenario_truth(stem: str) -> dict:
    """The failures simulated for a sample log, from its scenario file."""
    sample = next(s for s in SAMPLES if s.stem == stem)
    return tomllib.loads((ROOT / "pipelines" / "scenarios" / f"{sample.scenario}.toml").read_text())


def make_log(path: Path, style: str = "osc", **sections) -> Path:
    """Simulate a short scenario: sections are TOML tables, e.g. scenario={...}, failures=[...]."""
    doc = {"scenario": {"name": path.stem, "duration_s": 600.0, "seed": 3}, "wind": {"speed_mps": 12.0,
                                                                                    "from_deg": 60.0}}
    for k, v in sections.items():
        doc[k] = {**doc.get(k, {}), **v} if isinstance(v, dict) else v
    sc = parse_scenario(doc, path.stem)
    v, text = resolve_vessel(sc.vessel)
    write_simulated_log(sc, "", v, text, path, style)
    return path
