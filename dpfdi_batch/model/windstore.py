"""Saved wind fits: each voyage's fit as JSON beside its summary, and a per-vessel store from which a later
voyage takes the vessel's last good fit as its prior (so a voyage whose own data are poor still has curves
learnt from this vessel, not only the table row)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from ..errors import WindFitFileError
from ..logio.writer import write_bytes_atomic
from ..safetext import file_name
from .windcoef import FourierWind, TabulatedWind
from .windfit import CoveredCurve, WindFit, WindFitConfig, WindPrior

FORMAT = "dpfdi.windfit/1"
SUFFIX = ".windfit.json"
BASELINE_NAME = "baseline" + SUFFIX  # a fit pinned as a vessel's baseline (after a dry-dock, a trial)
STORE_PRIOR = "last good fit of this vessel"  # how a prior taken from the store begins its source text


@dataclass(frozen=True)
class SavedFit:
    """A wind fit read back from its JSON document."""

    path: Path
    vessel: str
    input: str
    log_start_ns: int
    curve: CoveredCurve
    good: bool

    def as_prior(self) -> WindPrior:
        when = datetime.fromtimestamp(self.log_start_ns / 1e9, UTC).strftime("%Y-%m-%d %H:%M UTC")
        return WindPrior(self.curve, f"{STORE_PRIOR}: {self.input} (voyage of {when}), {self.path}")


def is_good(fit: WindFit, validation, config: WindFitConfig) -> tuple[bool, str]:
    """A fit worth reusing: a long enough span and a validated trajectory error within the configured limits.
    A narrow angle range is no bar: outside it the fit carries its own prior forward."""
    if any(f.startswith("fit span") for f in fit.flags_):
        return False, "fit span too short"
    if validation is None:
        return False, "no validation windows"
    pos, hdg = validation.position_rms_m, validation.heading_rms_deg
    if pos > config.good_position_rms_m or hdg > config.good_heading_rms_deg:
        return False, (f"validation error {pos:.1f} m / {hdg:.1f} deg RMS above "
                       f"{config.good_position_rms_m:g} m / {config.good_heading_rms_deg:g} deg")
    return True, "span and validation within limits"


def fit_document(fit: WindFit, validation, config: WindFitConfig, vessel: str, input_name: str,
                 log_start_ns: int) -> dict:
    """The JSON document of one voyage's fit: enough to rebuild its curves, and to judge it."""
    good, why = is_good(fit, validation, config)
    c = fit.curve_
    k = FourierWind.n_params(c.fitted.order)
    return {
        "format": FORMAT, "input": input_name, "vessel": vessel, "log_start_ns": int(log_start_ns),
        "form": fit.form_, "order": c.fitted.order, "theta": list(c.fitted.theta), "theta_std": list(fit.theta_std_),
        "theta_covariance": fit.covariance_[:k, :k].tolist(),
        "prior_source": fit.prior_source_, "prior_table": [list(r) for r in TabulatedWind.of(c.prior).values],
        "covered": {"center_deg": float(np.rad2deg(c.center_rad)),
                    "half_width_deg": float(np.rad2deg(c.half_width_rad)), "blend_deg": float(np.rad2deg(c.blend_rad))},
        "gamma_range_deg": list(fit.gamma_range_deg_), "span_s": list(fit.span_s_), "flags": list(fit.flags_),
        "bias_n": fit.bias_n_.tolist(), "residual_rms_n": list(fit.residual_rms_n_),
        "validation": None if validation is None else validation.scores(),
        "good": good, "good_reason": why,
    }


def _theta(doc: dict, key: str, order: int, path: Path) -> tuple[float, ...]:
    v = doc.get(key)
    if not isinstance(v, list) or len(v) != FourierWind.n_params(order) or not all(
            isinstance(x, (int, float)) and np.isfinite(x) for x in v):
        raise WindFitFileError(f"{path}: {key} must be a list of {FourierWind.n_params(order)} finite numbers")
    return tuple(float(x) for x in v)


def load_fit(path: Path) -> SavedFit:
    """Read a saved fit; a file that is not one gets an error naming it and the problem."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise WindFitFileError(f"{path}: not a readable wind fit ({err})") from err
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise WindFitFileError(f"{path}: format is not {FORMAT!r}")
    order = doc.get("order")
    cov = doc.get("covered")
    if not isinstance(order, int) or order < 1 or not isinstance(cov, dict):
        raise WindFitFileError(f"{path}: order and covered are required")
    try:
        centre, half, blend = (float(cov[k]) for k in ("center_deg", "half_width_deg", "blend_deg"))
        start = int(doc["log_start_ns"])
        vessel, input_name, good = str(doc["vessel"]), str(doc["input"]), bool(doc["good"])
    except (KeyError, TypeError, ValueError) as err:
        raise WindFitFileError(f"{path}: missing or malformed key ({err})") from err
    table = doc.get("prior_table")
    if not isinstance(table, list) or len(table) < 36 or not all(
            isinstance(r, list) and len(r) == 3 and all(isinstance(x, (int, float)) and np.isfinite(x) for x in r)
            for r in table):
        raise WindFitFileError(f"{path}: prior_table must be a list of at least 36 rows of 3 finite numbers")
    curve = CoveredCurve(FourierWind(order, _theta(doc, "theta", order, path)),
                         TabulatedWind(tuple(tuple(float(x) for x in r) for r in table)),
                         np.deg2rad(centre), np.deg2rad(half), max(np.deg2rad(blend), 1e-6))
    return SavedFit(path, vessel, input_name, start, curve, good)


def _slug(name: str) -> str:
    return file_name(name, "vessel")


def store_path(store: Path, vessel: str, log_start_ns: int, stem: str) -> Path:
    """Where a voyage's fit goes in the store: one folder per vessel, files ordered by voyage start."""
    when = datetime.fromtimestamp(log_start_ns / 1e9, UTC).strftime("%Y%m%dT%H%M%SZ")
    return Path(store) / _slug(vessel) / f"{when}-{_slug(stem)}{SUFFIX}"


def save_fit(path: Path, doc: dict) -> Path:
    write_bytes_atomic(path, (json.dumps(doc, indent=2) + "\n").encode())
    return path


def save_voyage_fit(doc: dict, stem: str, out_dir: Path | None, store: Path | None) -> tuple[Path | None, Path | None]:
    """Write a voyage's fit document as `<stem>.windfit.json` into `out_dir` (if given) and, when it is good,
    into the store (if given); returns the two paths written, None where nothing was."""
    beside = save_fit(Path(out_dir) / f"{stem}{SUFFIX}", doc) if out_dir is not None else None
    stored = None
    if store is not None and doc["good"]:
        stored = save_fit(store_path(store, doc["vessel"], doc["log_start_ns"], stem), doc)
    return beside, stored


def _good_fits(store: Path, vessel: str) -> tuple[list[SavedFit], list[str]]:
    """The vessel's good fits in the store, and a warning for each file there that could not be read."""
    folder = Path(store) / _slug(vessel)
    found, warnings = [], []
    for path in sorted(folder.glob(f"*{SUFFIX}")) if folder.is_dir() else []:
        if path.name == BASELINE_NAME:
            continue
        try:
            saved = load_fit(path)
        except WindFitFileError as err:
            warnings.append(f"wind store: skipped {err}")
            continue
        if saved.good and saved.vessel == vessel:
            found.append(saved)
    return found, warnings


def last_good_fit(store: Path, vessel: str, log_start_ns: int, input_name: str) -> tuple[SavedFit | None, list[str]]:
    """The vessel's good fit nearest before this voyage (else nearest after it), never this voyage's own; and a
    warning for each file of the store that could not be read."""
    found, warnings = _good_fits(store, vessel)
    found = [s for s in found if not (s.input == input_name and s.log_start_ns == log_start_ns)]
    before = [s for s in found if s.log_start_ns <= log_start_ns]
    if before:
        return max(before, key=lambda s: s.log_start_ns), warnings
    return (min(found, key=lambda s: s.log_start_ns) if found else None), warnings


def baseline_fit(store: Path, vessel: str) -> tuple[SavedFit | None, list[str]]:
    """The vessel's baseline in the store: `<vessel>/baseline.windfit.json` where one is pinned, else the vessel's
    earliest good fit, which later voyages never change; and a warning for each file that could not be read."""
    pinned = Path(store) / _slug(vessel) / BASELINE_NAME
    if pinned.is_file():
        return load_fit(pinned), []
    found, warnings = _good_fits(store, vessel)
    return (min(found, key=lambda s: (s.log_start_ns, s.path.name)) if found else None), warnings
