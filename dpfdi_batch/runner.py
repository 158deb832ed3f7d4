"""The I/O shell around the pure core: resolve the vessel, read, analyse, write outputs atomically."""

from __future__ import annotations

import difflib
import hashlib
import json
import tempfile
from collections.abc import Callable
from contextlib import contextmanager, nullcontext
from dataclasses import asdict, dataclass
from pathlib import Path

from . import __version__
from .errors import DpfdiError, LogReadError, VesselFileError
from .fdi.analysis import Analysis, analyze_voyage, with_baseline
from .fdi.methods import METHODS
from .fdi.reserve import with_reserve
from .ingest import Voyage, build_voyage, load_pipeline
from .ingest.pipeline import BUILTIN, builtin_wants
from .logio.reader import RawLog, read_log
from .logio.writer import write_bytes_atomic
from .model.vessel import Vessel, load_vessel, vessel_from_text
from .model.windfit import WindPrior
from .model.windstore import (
    baseline_fit,
    fit_document,
    is_good,
    last_good_fit,
    load_fit,
    save_fit,
    save_voyage_fit,
    store_path,
)
from .outputset import OutputSet, staged_prefix
from .processing import PROCESSING, Processing, is_processing_file, load_processing
from .report.summary import build_summary, summary_bytes, verdict_text
from .resources import default_vessel_path

DEFAULT_OUT = Path("dpfdi-out")
ANALYZE_STAGES = 5  # reading, analysing, report, annotated copy, summary (the stages `progress` hears of)
MIN_WINDOW_CALIBRATION_S = 1800.0  # a time window is calibrated on at least this much log around it
EMBEDDED_VESSEL = "vessel.toml"
DEFAULT_VESSEL_SOURCE = "default paper vessel (OSV-83)"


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
    return load_vessel(default_vessel_path()), DEFAULT_VESSEL_SOURCE


def check_out_dir(out: Path, option: str = "--out", probe: str = ".dpfdi-probe-") -> None:
    """The output folder exists or can be made, is a folder, and takes a file (a file named `probe`..., made and
    removed): checked before any analysis."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise DpfdiError(f"{out}: {option} is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
        if not out.is_dir():
            raise DpfdiError(f"{out}: {option} is not a folder")
        with tempfile.NamedTemporaryFile(dir=out, prefix=probe):
            pass
    except OSError as err:
        raise DpfdiError(f"{out}: cannot write outputs there ({err.strerror or err})") from err


@contextmanager
def out_folder(out: Path, option: str = "--out", probe: str = ".dpfdi-probe-"):
    """The output folder checked (check_out_dir) for the run inside; the folders this made are removed again when
    the run fails and left them empty, so a log that cannot be analysed leaves no empty folder behind."""
    out = Path(out)
    made = [p for p in (out, *out.parents) if not p.exists()]  # deepest first
    check_out_dir(out, option, probe)
    try:
        yield out
    except BaseException:
        for folder in made:
            try:
                folder.rmdir()  # only an empty one
            except OSError:
                break
        raise


def load_voyage(log: Path, vessel_path: Path | None = None, pipeline: Path | str | None = None
                ) -> tuple[Voyage, str]:
    voyage, source, _ = _read_voyage(log, vessel_path, pipeline)
    return voyage, source


@dataclass(frozen=True)
class FileFacts:
    """What reading the file found out about it as a file: its sha256, and whether it was read intact (no
    damage, nothing after its end), which the annotated copy needs to copy it chunk for chunk."""

    sha256: str
    intact: bool


def _read_voyage(log: Path, vessel_path: Path | None, pipeline: Path | str | None,
                 processing: Processing | None = None) -> tuple[Voyage, str, FileFacts]:
    """The voyage, where its vessel came from, and the file's facts; the decoded log is dropped here. A processing
    pipeline's resampling (rate, longest gap) overrides the logger mapping's."""
    pipe = load_pipeline(pipeline) if pipeline else None
    raw = read_log(log, pipe.wants() if pipe else builtin_wants())  # a topic the mapping does not read is not decoded
    vessel, source = resolve_vessel(raw, vessel_path)
    grid = {} if processing is None else {"rate_hz": processing.rate_hz, "max_gap_s": processing.max_gap_s}
    return build_voyage(raw, vessel, pipe, **grid), source, FileFacts(raw.sha256, raw.intact)


METHOD_PIPELINES = {"default": "nightly", "paper": "paper"}  # --method NAME runs the shipped pipeline of that method


def resolve_processing(method: str = "default", processing: Path | str | None = None) -> Processing:
    """The processing pipeline of a run: the one given (a shipped name or a file), else the shipped pipeline of
    `method`; both a non-default method and a pipeline is a contradiction."""
    if method not in METHODS:
        raise DpfdiError(f"unknown method {method!r}; choose one of {sorted(METHODS)}")
    if processing is None:
        return load_processing(METHOD_PIPELINES[method])
    if method != "default":
        raise DpfdiError(f"--method {method} and the processing pipeline {processing} both choose the method; "
                         "give one")
    return load_processing(processing)


def split_pipeline(spec: str | None) -> tuple[str | None, str | None]:
    """--pipeline names a processing pipeline (nightly, incident, paper or such a file) or, as before, a logger
    mapping (osc, vessel or a mapping file): (processing, mapping), one of them None."""
    if spec is None:
        return None, None
    if spec in PROCESSING or (Path(spec).is_file() and is_processing_file(Path(spec))):
        return spec, None
    if spec not in BUILTIN and not Path(spec).exists():
        names = [*PROCESSING, *BUILTIN]
        near = difflib.get_close_matches(spec, names, n=1)
        raise DpfdiError(f"--pipeline {spec}: no such file, nor a shipped pipeline"
                         + (f" (did you mean {near[0]}?)" if near else "")
                         + f"; processing pipelines: {', '.join(PROCESSING)}; logger mappings: {', '.join(BUILTIN)}, "
                         "or the path of a pipeline file (pipelines/loggers/ has templates)")
    return None, spec


def _file_or_name(path: Path | str | None) -> str:
    """A file given by path stands for its content; a built-in name (or nothing) for itself."""
    if path is None:
        return ""
    p = Path(path)
    if p.is_file():
        return hashlib.sha256(p.read_bytes()).hexdigest()
    return str(path)


def configuration_sha256(processing: Processing, pipeline: Path | str | None, vessel_path: Path | None, report: bool,
                         annotated: bool) -> str:
    """What besides the input decides a run's outputs: the tool version, the processing pipeline (its file and
    the method's every parameter), the logger mapping and vessel files' contents, the outputs asked for. A batch
    skips a log whose summary holds the same hash and the same input hash (a wind store's contents are not in it:
    `--force` after editing one)."""
    doc = {"tool_version": __version__, "method": asdict(processing.method), "processing": processing.sha256,
           "pipeline": _file_or_name(pipeline), "vessel": _file_or_name(vessel_path), "report": report,
           "annotated": annotated}
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()


def _wind_prior(voyage: Voyage, config, log: Path, wind_store: Path | None) -> tuple[WindPrior | None, list[str]]:
    """The vessel's last good fit from the store, as the prior of this voyage's fit."""
    if wind_store is None or config.wind_model != "fitted":
        return None, []
    saved, warnings = last_good_fit(wind_store, voyage.vessel.name, voyage.start_ns, log.name)
    return (None if saved is None else saved.as_prior()), warnings


def _baseline(analysis, log: Path, wind_store: Path | None,
              baseline: Path | None) -> tuple[object, dict | None, list[str]]:
    """The vessel's baseline wind curves (a fit file given, else the store's baseline, else, the store having
    none yet, this voyage's own fit if good: it becomes the store's earliest), what they are, and warnings."""
    vessel = analysis.voyage.vessel.name
    if baseline is not None:
        saved, warnings = load_fit(baseline), []
    elif wind_store is not None:
        saved, warnings = baseline_fit(wind_store, vessel)
    else:
        return None, None, []
    if saved is not None:
        if saved.vessel != vessel:
            warnings = [*warnings, f"baseline {saved.path} is a fit of vessel {saved.vessel!r}, not {vessel!r}"]
        return saved.curve, {"voyage": saved.input, "log_start_ns": saved.log_start_ns, "fit": str(saved.path)}, \
            warnings
    fit = analysis.fit
    if fit is not None and is_good(fit, analysis.validation, analysis.method.wind)[0]:
        return fit.curve_, {"voyage": log.name, "log_start_ns": analysis.voyage.start_ns,
                            "fit": "this voyage's own (the store had no baseline for the vessel yet)"}, warnings
    return None, None, [*warnings, "no baseline for thruster health: the store has no good fit of this vessel and "
                        "this voyage's own fit is not good"]


def _degrade(summary: dict, warnings: list[str]) -> None:
    """Add warnings found after the analysis (wind store, annotated copy) to the summary, marking it degraded."""
    if warnings:
        summary["warnings"] = summary["warnings"] + warnings
        summary["status"] = "degraded"


def analyze_file(log: Path, out_dir: Path = DEFAULT_OUT, vessel_path: Path | None = None, method: str = "default",
                 pipeline: Path | str | None = None, report: bool | None = None, annotated: bool | None = None,
                 command: str = "", wind_store: Path | None = None, processing: Path | str | None = None,
                 window: tuple[str | None, str | None] | None = None, evidence_dir: Path | None = None,
                 progress: Callable[[str], None] | None = None, baseline: Path | None = None) -> RunResult:
    """Analyse one log; write into `out_dir` the wind fit, the PNG figures and HTML report, the annotated MCAP
    and, last, `<stem>.summary.json`. Every file appears whole under its final name or not at all. With a
    `wind_store`, the vessel's last good fit there is the wind fit's prior, and a good fit is added to it.
    `pipeline` is the logger mapping, `processing` the processing pipeline (default: the one of `method`);
    `report` and `annotated` left None take the processing pipeline's outputs. `window` (from, to) as seconds
    since the log's start or UTC times: only that window is judged, calibrated on the log around it.
    `evidence_dir`: a folder for the evidence bundle (report.bundle), written after the rest of the set.
    `progress` is told each stage as it starts (ANALYZE_STAGES), for a progress bar. `baseline`: a wind fit file
    whose curves the thruster health against a baseline is measured with (default: the wind store's, see
    windstore.baseline_fit)."""
    step = progress or (lambda _stage: None)
    proc = resolve_processing(method, processing)
    report = proc.outputs.report if report is None else report
    annotated = proc.outputs.annotated_mcap if annotated is None else annotated
    log, out_dir = Path(log), Path(out_dir)
    evidence = nullcontext() if evidence_dir is None else out_folder(Path(evidence_dir), "--evidence")
    with out_folder(out_dir, probe=f"{staged_prefix(log.stem)}probe-"), evidence:
        step("reading the log")
        voyage, source, facts = _read_voyage(log, vessel_path, pipeline, proc)
        voyage, span = _restricted(voyage, window, proc)
        step("calibrating, detecting, isolating")
        analysis, base_record, found = _analysed(voyage, proc, log, wind_store, baseline, span)
        summary = _summary(analysis, log, source, base_record, proc, span, facts,
                           configuration_sha256(proc, pipeline, vessel_path, report, annotated), found)
        with OutputSet(out_dir, log.stem) as outputs:
            fit_doc, stored = _wind_fit_file(outputs, analysis, log, wind_store, summary)
            reps = None
            if evidence_dir is not None or (report and "replay" in proc.outputs.figures):
                from .fdi.replay import replays  # lazy: only runs that draw or bundle replays need it

                reps = replays(analysis, proc.outputs.replay_s)
            if report or annotated:
                _report_and_copy(outputs, log, analysis, summary, proc, (report, annotated), reps, facts, source,
                                 command, step)
            summary["outputs"] = list(outputs.names)
            if evidence_dir is not None:  # its own set, in its own folder, with the summary as it will stand
                from .report.bundle import write_evidence  # lazy: pyarrow is only needed for the bundle

                summary["evidence"] = str(evidence_dir)
                write_evidence(evidence_dir, analysis, summary, fit_doc, reps, command)
            if stored is not None:  # into the store only once the rest of the set is whole
                save_fit(stored, fit_doc)
            step("writing the summary")
            path = outputs.commit(summary_bytes(summary))
    return RunResult(summary, path, analysis)


def _restricted(voyage: Voyage, window: tuple[str | None, str | None] | None, proc: Processing):
    """The voyage cut to the judged window with its calibration margin, and the window (None: the whole log)."""
    if window is None or window == (None, None):
        return voyage, None
    from .timewindow import restrict  # lazy: only incident runs cut a window

    return restrict(voyage, window[0], window[1], proc.calibration_margin_s, MIN_WINDOW_CALIBRATION_S)


def _analysed(voyage: Voyage, proc: Processing, log: Path, wind_store: Path | None, baseline: Path | None,
              span) -> tuple[Analysis, dict | None, list[str]]:
    """The analysis (with thruster health against the baseline where there is one, and the reserve), what the
    baseline is, and the
    warnings found on the way (the wind store's, the baseline's)."""
    prior, prior_warnings = _wind_prior(voyage, proc.method, log, wind_store)
    analysis = analyze_voyage(voyage, proc.method, wind_prior=prior,
                              detect_between=None if span is None else (span.from_s, span.to_s))
    base_curve, base_record, base_warnings = _baseline(analysis, log, wind_store, baseline)
    if base_curve is not None:
        analysis = with_baseline(analysis, base_curve)
    analysis, reserve_warnings = with_reserve(analysis)
    return analysis, base_record, [*prior_warnings, *base_warnings, *reserve_warnings]


def _summary(analysis: Analysis, log: Path, source: str, base_record: dict | None, proc: Processing, span,
             facts: FileFacts, configuration: str, found: list[str]) -> dict:
    """The run's summary as the analysis and the run's facts make it, before any output is written."""
    summary = build_summary(analysis, log.name, source, base_record)
    summary["processing"] = proc.record()
    if span is not None:
        summary["window"] = span.record()
    summary["input_sha256"] = facts.sha256
    summary["configuration_sha256"] = configuration
    warnings = [*analysis.voyage.vessel.warnings, *found]
    if source == DEFAULT_VESSEL_SOURCE:
        warnings.append("no vessel file given (--vessel) and none attached to the log: the paper's OSV-83 was used, "
                        "so thruster ratings, geometry and M, D may not be this vessel's")
    _degrade(summary, warnings)
    return summary


def _wind_fit_file(outputs: OutputSet, analysis: Analysis, log: Path, wind_store: Path | None, summary: dict):
    """Stage the voyage's wind fit file and say in the summary whether it is good and where the store takes it;
    the fit document and its place in the store (None: not stored), or (None, None) without a fit."""
    if analysis.fit is None:
        return None, None
    fit_doc = fit_document(analysis.fit, analysis.validation, analysis.method.wind, analysis.voyage.vessel.name,
                           log.name, analysis.voyage.start_ns)
    beside, _ = save_voyage_fit(fit_doc, outputs.stem, outputs.stage, None)
    outputs.add(beside.name)
    stored = store_path(wind_store, fit_doc["vessel"], fit_doc["log_start_ns"], outputs.stem) \
        if wind_store is not None and fit_doc["good"] else None
    summary["wind_fit"].update({"good": fit_doc["good"], "good_reason": fit_doc["good_reason"],
                                "stored_as": None if stored is None else str(stored)})
    return fit_doc, stored


def _report_and_copy(outputs: OutputSet, log: Path, analysis: Analysis, summary: dict, proc: Processing,
                     wanted: tuple[bool, bool], reps, facts: FileFacts, source: str, command: str, step) -> None:
    """Stage the figures and the page, and the annotated copy of `log` (`wanted`: report, annotated); the summary
    says how the copy was made and, where it could not be, that it is missing (the page staged again to say so)."""
    from .fdi.evidence import evidence  # lazy: the evidence series are only built for these outputs

    report, annotated = wanted
    ev = evidence(analysis)
    figures = _figures(outputs, analysis, ev, proc, reps, step) if report else {}
    if report:
        outputs.add(f"{outputs.stem}.report.html")
    summary["outputs"] = [*outputs.names, f"{outputs.stem}.annotated.mcap"] if annotated else list(outputs.names)
    plan = _copy_plan(log, facts, summary) if annotated else None
    html_text = _write_report(outputs.stage, outputs.stem, summary, figures, command, facts.sha256) if report else ""
    if annotated and not _annotated_copy(outputs, log, plan, analysis, ev, summary, html_text, facts, source,
                                         command, step):
        summary["outputs"] = list(outputs.names)
        if report:  # the page says what was written
            _write_report(outputs.stage, outputs.stem, summary, figures, command, facts.sha256)


def _figures(outputs: OutputSet, analysis: Analysis, ev, proc: Processing, reps, step) -> dict:
    from .report.figures import all_figures  # lazy: matplotlib only where the report is drawn

    step("drawing the report")
    figures = all_figures(analysis, ev, proc.outputs.figures, reps)
    for key, png in figures.items():
        outputs.write(f"{key}.png", png)
    return figures


def _copy_plan(log: Path, facts: FileFacts, summary: dict):
    """How the annotated copy will be made (chunk for chunk, or re-packed from a damaged input), said in the
    summary before the summary is final, since the copy attaches it."""
    from .logio.copying import plan_copy  # lazy: only runs that write the copy

    plan = plan_copy(log, facts.intact)
    if not plan.verbatim:
        _degrade(summary, [f"annotated MCAP: {plan.reason}, so its readable records were re-packed instead of "
                           "copied chunk for chunk (damaged chunks and records left out)"])
    return plan


def _annotated_copy(outputs: OutputSet, log: Path, plan, analysis: Analysis, ev, summary: dict, html_text: str,
                    facts: FileFacts, source: str, command: str, step) -> bool:
    """Stage the annotated MCAP with the summary and page attached; False (the summary degraded) where the input
    could not be copied."""
    from .report.annotated import write_annotated  # lazy: only runs that write the copy

    meta = {"dpfdi.analysis": {
        "method": analysis.method.name, "parameters": json.dumps(summary["parameters"]),
        "threshold": json.dumps(summary["threshold"]), "tool_version": summary["tool_version"],
        "input_sha256": facts.sha256, "command": command, "vessel_source": source}}
    if "wind_fit" in summary:
        meta["dpfdi.wind_fit"] = {"fit": json.dumps(summary["wind_fit"]),
                                  "validation": json.dumps(summary.get("validation"))}
    atts = {f"{outputs.stem}.summary.json": ("application/json", summary_bytes(summary))}  # as it will stand
    if html_text:
        atts[f"{outputs.stem}.report.html"] = ("text/html", html_text.encode())
    try:
        step("writing the annotated MCAP")
        write_annotated(log, outputs.path("annotated.mcap"), plan, analysis, ev, meta, atts)
    except LogReadError as err:
        _degrade(summary, [f"annotated MCAP not written: {err}"])
        return False
    outputs.add(f"{outputs.stem}.annotated.mcap")
    return True


def _write_report(stage: Path, stem: str, summary: dict, figures: dict, command: str, sha: str) -> str:
    from .report.html import render

    text = render(summary, verdict_text(summary), figures, command, sha)
    write_bytes_atomic(stage / f"{stem}.report.html", text.encode())
    return text
