"""Access to the data files shipped with the package: JSON schemas, pipelines, vessels, scenarios.

In a wheel they live inside the package (`dpfdi_batch/schemas`, `dpfdi_batch/pipelines`); in a source
checkout they are the repository's top-level `schemas/` and `pipelines/` folders.
"""

from __future__ import annotations

import json
from functools import cache
from importlib import resources
from importlib.resources.abc import Traversable
from pathlib import Path


def data_dir(name: str) -> Traversable:
    """The shipped folder `name` ("schemas" or "pipelines")."""
    packaged = resources.files("dpfdi_batch") / name
    if packaged.is_dir():
        return packaged
    return Path(__file__).resolve().parent.parent / name


@cache
def schema_text(schema_name: str) -> str:
    """The JSON Schema text registered for `schema_name`, e.g. "dpfdi.VesselPose"."""
    return (data_dir("schemas") / f"{schema_name}.json").read_text(encoding="utf-8")


def schema_fields(schema_name: str) -> tuple[str, ...]:
    """Required top-level fields of a shipped schema."""
    return tuple(json.loads(schema_text(schema_name))["required"])


def default_vessel_path() -> Traversable:
    """The paper's vessel (OSV-83), used when neither the command line nor the log gives one."""
    return data_dir("pipelines") / "vessels" / "osv83.toml"


def scenario_path(name: str) -> Traversable:
    """A shipped simulator scenario by stem name."""
    return data_dir("pipelines") / "scenarios" / f"{name}.toml"
