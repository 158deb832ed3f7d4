"""Processing pipelines: the method's every parameter, the resampling and the outputs, as a documented TOML file.

`pipelines/nightly.toml` (the default of `analyze` and `batch`), `pipelines/incident.toml` and
`pipelines/paper.toml` are shipped; a bare name finds one of them, a path takes the user's own. Sections group
the parameters by step; every key is a field of MethodConfig (or of WindFitConfig under [wind_fit]), so a file
can state any of them and leave the rest at the paper's values. Unknown keys and out-of-range values are errors
naming the file and the key.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, fields, replace
from pathlib import Path

from .errors import PipelineFileError
from .fdi.methods import MethodConfig, check_config
from .model.windfit import WindFitConfig
from .resources import data_dir
from .tomlfile import read_toml

PROCESSING = ("nightly", "incident", "paper")  # shipped processing pipelines, by name
DEFAULT_PROCESSING = "nightly"

SECTIONS: dict[str, tuple[str, ...]] = {
    "calibration": ("calibration", "calibration_passes", "calibration_s", "fit_fraction", "untrusted_fit",
                    "wind_model", "wave_drift", "wave_drift_min_r2", "wave_drift_axes", "wave_drift_glr_ratios"),
    "detection": ("window_s", "step_s", "residual", "threshold", "k", "envelope_quantile", "envelope_median_ratio",
                  "envelope_margin", "envelope_floor_m", "init", "bias", "bias_memory_s", "bias_memories",
                  "bias_least_s", "bias_short_margin", "cusum_reference", "cusum_limit", "cusum_min_duration_s",
                  "glr_ratio", "glr_memory_s", "glr_horizon_s", "glr_grid_s", "glr_smooth_s", "slow_glr_ratio",
                  "slow_glr_memory_s", "slow_glr_smooth_s", "min_explained", "evidence_needs_group",
                  "min_duration_s", "excursion_episodes", "confirm_final", "end_after_clean_windows", "back_ratio",
                  "back_min_signature", "standing_back_ratio", "end_unsettled"),
    "isolation": ("isolation", "isolation_horizon_s", "isolation_windows", "episode_isolation_windows",
                  "effectiveness_grid", "window_dof", "model_error", "decide_probability", "later_failures",
                  "later_unless_back", "gain_grid"),
}
WIND_FIT_KEYS = tuple(f.name for f in fields(WindFitConfig))
OTHER = {
    "pipeline": {"name": str, "description": str, "method": str, "steps": list},
    "resample": {"rate_hz": float, "max_gap_s": float},
    "window": {"calibration_margin_s": float},
    "outputs": {"report": bool, "annotated_mcap": bool, "figures": list, "replay_s": float},
}
STEPS = ("resample", "calibrate", "detect", "isolate", "health", "report")
FIGURES = ("residual", "zooms", "track", "thrust", "health", "capability", "windfit", "validation", "probabilities",
           "modes", "replay")
# (low, high, low inclusive): a value outside is an error naming the key
RANGES: dict[str, tuple[float, float, bool]] = {
    "window_s": (0.0, 3600.0, False), "step_s": (0.0, 3600.0, False), "k": (0.0, 100.0, True),
    "envelope_quantile": (0.0, 1.0, False), "envelope_median_ratio": (0.0, 100.0, True),
    "envelope_margin": (0.0, 100.0, False), "envelope_floor_m": (0.0, 1000.0, True),
    "bias_memory_s": (0.0, 86400.0, False), "bias_least_s": (0.0, 86400.0, True),
    "bias_short_margin": (0.0, 100.0, True), "cusum_reference": (0.0, 10.0, True), "cusum_limit": (0.0, 100.0, True),
    "cusum_min_duration_s": (0.0, 86400.0, True), "min_explained": (0.0, 1.0, True),
    "glr_ratio": (0.0, 1e6, True), "glr_memory_s": (0.0, 86400.0, False), "glr_horizon_s": (0.0, 86400.0, False),
    "glr_grid_s": (0.0, 3600.0, False), "glr_smooth_s": (0.0, 3600.0, True),
    "slow_glr_ratio": (0.0, 1e6, True), "slow_glr_memory_s": (0.0, 86400.0, False),
    "slow_glr_smooth_s": (0.0, 3600.0, True), "wave_drift_min_r2": (-1e6, 1.0, True),
    "min_duration_s": (0.0, 86400.0, True),
    "end_after_clean_windows": (1, 10_000, True), "back_ratio": (0.0, 10.0, True),
    "back_min_signature": (0.0, 1000.0, True), "standing_back_ratio": (0.0, 10.0, True),
    "isolation_horizon_s": (0.0, 86400.0, False), "isolation_windows": (1, 1000, True),
    "episode_isolation_windows": (0, 10_000, True),
    "window_dof": (0.0, 100.0, False), "model_error": (0.0, 10.0, True), "decide_probability": (0.0, 1.0, True),
    "calibration_passes": (1, 10, True), "calibration_s": (0.0, 86400.0, False), "fit_fraction": (0.0, 1.0, False),
    "rate_hz": (0.0, 1000.0, False), "replay_s": (0.0, 86400.0, False), "max_gap_s": (0.0, 86400.0, False),
    "calibration_margin_s": (0.0, 1e6, True),
}


@dataclass(frozen=True)
class Outputs:
    """What a run writes besides the summary."""

    report: bool = True
    annotated_mcap: bool = True  # analyze's default; batch writes the copy only when asked (--mcap)
    figures: tuple[str, ...] = FIGURES  # of the report; "replay": the counterfactual replay of each episode
    replay_s: float = 300.0  # longest replay after an episode's onset


@dataclass(frozen=True)
class Processing:
    """A processing pipeline: its method, resampling, time-window margin and outputs, and the file it came from."""

    name: str
    description: str
    method: MethodConfig
    rate_hz: float | None  # None: the logger mapping's rate
    max_gap_s: float | None
    calibration_margin_s: float  # with --from/--to: log kept on each side of the window for the calibration
    outputs: Outputs
    source: str  # the file's path, or "shipped <name>"
    sha256: str

    def record(self) -> dict:
        """For the summary: which pipeline, from where, its hash."""
        return {"name": self.name, "file": self.source, "sha256": self.sha256}


def processing_path(spec: str | Path) -> Path:
    """A shipped pipeline by bare name, else the path as given."""
    if isinstance(spec, str) and spec in PROCESSING:
        return Path(str(data_dir("pipelines") / f"{spec}.toml"))
    return Path(spec)


def is_processing_file(path: Path) -> bool:
    """A processing pipeline names its steps; a logger mapping has a [position] table instead."""
    try:
        doc, _ = read_toml(path, PipelineFileError, "pipeline")
    except PipelineFileError:
        return False
    return "steps" in doc.get("pipeline", {}) and "position" not in doc


def load_processing(spec: str | Path) -> Processing:
    """Read and check a processing pipeline (a shipped name or a path)."""
    path = processing_path(spec)
    doc, text = read_toml(path, PipelineFileError, "pipeline")
    where = str(path)
    known = set(SECTIONS) | set(OTHER) | {"wind_fit"}
    for section in doc:
        if section not in known:
            raise PipelineFileError(f"{where}: unknown section [{section}] (known: {', '.join(sorted(known))})")
        if not isinstance(doc[section], dict):
            raise PipelineFileError(f"{where}: {section} must be a table")
    head = doc.get("pipeline", {})
    _check_keys(where, doc)
    method_fields = {k: v for s in SECTIONS for k, v in doc.get(s, {}).items()}
    wind = {k: v for k, v in doc.get("wind_fit", {}).items()}
    defaults = MethodConfig(name="?")
    for key, value in method_fields.items():
        method_fields[key] = _typed(where, key, value, getattr(defaults, key))
    for key, value in wind.items():
        wind[key] = _typed(where, f"wind_fit.{key}", value, getattr(WindFitConfig(), key))
    name = _typed(where, "pipeline.name", head.get("name", path.stem), "")
    method = replace(defaults, name=_typed(where, "pipeline.method", head.get("method", name), ""),
                     wind=WindFitConfig(**wind), **method_fields)
    try:
        check_config(method)
    except ValueError as err:
        raise PipelineFileError(f"{where}: {err}") from None
    steps = head.get("steps", list(STEPS))
    bad = [s for s in steps if s not in STEPS] if isinstance(steps, list) else [steps]
    if bad:
        raise PipelineFileError(f"{where}: pipeline.steps: unknown step {bad[0]!r} (known: {', '.join(STEPS)})")
    out = doc.get("outputs", {})
    figures = tuple(out.get("figures", FIGURES))
    unknown = [f for f in figures if f not in FIGURES]
    if unknown:
        raise PipelineFileError(f"{where}: outputs.figures: unknown figure {unknown[0]!r} (known: "
                                f"{', '.join(FIGURES)})")
    report = bool(out.get("report", True)) and "report" in steps
    outputs = Outputs(report, bool(out.get("annotated_mcap", True)), figures, float(out.get("replay_s", 300.0)))
    res = doc.get("resample", {})
    shipped = isinstance(spec, str) and spec in PROCESSING
    return Processing(name, str(head.get("description", "")), method, res.get("rate_hz"), res.get("max_gap_s"),
                      float(doc.get("window", {}).get("calibration_margin_s", 3600.0)), outputs,
                      f"shipped {spec}" if shipped else where, hashlib.sha256(text.encode()).hexdigest())


def _check_keys(where: str, doc: dict) -> None:
    """Every key known to its section, of the right type and in range."""
    for section, table in doc.items():
        if section in SECTIONS or section == "wind_fit":
            allowed = SECTIONS.get(section, WIND_FIT_KEYS)
            for key in table:
                if key not in allowed:
                    raise PipelineFileError(f"{where}: unknown key {section}.{key} (known there: "
                                            f"{', '.join(allowed)})")
        else:
            for key, value in table.items():
                kind = OTHER[section].get(key)
                if kind is None:
                    raise PipelineFileError(f"{where}: unknown key {section}.{key} (known there: "
                                            f"{', '.join(OTHER[section])})")
                _typed(where, f"{section}.{key}", value, kind())
        for key, value in table.items():
            _in_range(where, f"{section}.{key}", key, value)


def _typed(where: str, key: str, value, like):
    """`value` as the type of `like` (an int is a float where a float is meant; lists are tuples)."""
    if isinstance(like, bool):
        ok = isinstance(value, bool)
    elif isinstance(like, float):
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        value = float(value) if ok else value
    elif isinstance(like, int):
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif isinstance(like, (tuple, list)):
        ok = isinstance(value, list)
        value = tuple(value) if ok and isinstance(like, tuple) else value
    else:
        ok = isinstance(value, type(like))
    if not ok:
        raise PipelineFileError(f"{where}: {key} = {value!r} should be a {type(like).__name__}")
    return value


def _in_range(where: str, key: str, name: str, value) -> None:
    if name not in RANGES or isinstance(value, bool) or not isinstance(value, (int, float)):
        return
    lo, hi, closed = RANGES[name]
    if not ((lo <= value if closed else lo < value) and value <= hi):
        raise PipelineFileError(f"{where}: {key} = {value!r} is out of range ({'[' if closed else '('}{lo:g}, "
                                f"{hi:g}])")
