"""The I/O shell around the pure core: resolve the vessel, read, analyse, write outputs atomically."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from .analysis import Analysis, analyze_voyage
from .errors import DpfdiError, VesselFileError
from .ingest import Voyage, build_voyage, load_pipeline
from .logio.reader import RawLog, read_log
from .logio.writer import write_bytes_atomic
from .methods import METHODS
from .resources import default_vessel_path
from .summary import build_summary
from .vessel import Vessel, load_vessel, vessel_from_text

DEFAULT_OUT = Path("dpfdi-out")
EMBEDDED_VESSEL = "vessel.toml"


@dataclass(frozen=True)
class RunResult:
    summary: dict
    summary_path: Path
    analysis: Analysis


def resolve_vessel(raw: RawLog, vessel_path: Path | None) -> tuple[Vessel, str]:
    """The vessel given on the command line, else one attached to the log, else the paper's vessel."""
    if vessel_path is not None:
        return load_vessel(vessel_path), f"file {vessel_path}"
    if EMBEDDED_VESSEL in raw.attachments:
        try:
            text = raw.attachments[EMBEDDED_VESSEL].decode("utf-8")
        except UnicodeDecodeError as err:
            raise VesselFileError(f"{raw.path}: attachment {EMBEDDED_VESSEL} is not UTF-8 text") from err
        return vessel_from_text(text, f"{raw.path}:{EMBEDDED_VESSEL}"), f"attachment {EMBEDDED_VESSEL} of the log"
    return load_vessel(default_vessel_path()), "default paper vessel (OSV-83)"


def load_voyage(log: Path, vessel_path: Path | None = None, pipeline: Path | str | None = None
                ) -> tuple[Voyage, str]:
    raw = read_log(log)
    vessel, source = resolve_vessel(raw, vessel_path)
    pipe = load_pipeline(pipeline) if pipeline else None
    return build_voyage(raw, vessel, pipe), source


def analyze_file(log: Path, out_dir: Path = DEFAULT_OUT, vessel_path: Path | None = None, method: str = "default",
                 pipeline: Path | str | None = None) -> RunResult:
    """Analyse one log and write `<stem>.summary.json` into `out_dir`."""
    if method not in METHODS:
        raise DpfdiError(f"unknown method {method!r}; choose one of {sorted(METHODS)}")
    voyage, source = load_voyage(log, vessel_path, pipeline)
    analysis = analyze_voyage(voyage, METHODS[method])
    summary = build_summary(analysis, Path(log).name, source)
    path = Path(out_dir) / f"{Path(log).stem}.summary.json"
    write_bytes_atomic(path, (json.dumps(summary, indent=2) + "\n").encode())
    return RunResult(summary, path, analysis)
