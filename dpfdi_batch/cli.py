"""The `dpfdi-batch` command line: thin commands that check arguments, call the library and turn its
errors into one readable line and an exit code."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .errors import DpfdiError
from .safetext import for_terminal

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Find thruster failures in DP vessel logs (MCAP), name the thruster and show the evidence.")

EXIT_OK, EXIT_FAILURE_FOUND, EXIT_BAD_INPUT = 0, 1, 2


def _fail(err: Exception) -> typer.Exit:
    typer.secho(f"error: {for_terminal(err)}", fg=typer.colors.RED, err=True)
    return typer.Exit(EXIT_BAD_INPUT)


def _command_line() -> str:
    """The command as typed, for the report's record of how the run was made."""
    import shlex
    import sys

    return shlex.join(["dpfdi-batch", *sys.argv[1:]])


def _run(label: str, fn):
    """Call the library; its errors become one line and exit code 2, never a traceback."""
    try:
        return fn()
    except DpfdiError as err:
        raise _fail(err) from None
    except Exception as err:
        raise _fail(RuntimeError(f"{label}: internal error ({type(err).__name__}: {err}); please report it")) from None


def _bar(stream, **kwargs):
    """A progress bar on `stream` where it is a terminal, else a context that yields None (lines instead)."""
    import contextlib

    return typer.progressbar(file=stream, **kwargs) if stream.isatty() else contextlib.nullcontext()


def _pipelines(pipeline: str | None, logger: str | None) -> tuple[str | None, str | None]:
    """(processing pipeline, logger mapping) from --pipeline and --logger."""
    from .runner import split_pipeline

    try:
        processing, mapping = split_pipeline(pipeline)
    except DpfdiError as err:
        raise _fail(err) from err
    if mapping is not None and logger is not None:
        raise _fail(DpfdiError(f"--pipeline {pipeline} is a logger mapping and so is --logger {logger}: give one"))
    return processing, mapping or logger


LogArg = Annotated[Path, typer.Argument(help="MCAP log to read (never modified).")]
VesselOpt = Annotated[Path | None, typer.Option("--vessel", help="Vessel TOML file (contract section 2). "
                      "Default: the vessel attached to the log, else the paper's OSV-83.")]
PipelineOpt = Annotated[str | None, typer.Option("--pipeline", help="Pipeline TOML mapping the log's topics, or "
                        "osc / vessel. Default: recognised from the topics.")]
ProcessingOpt = Annotated[str | None, typer.Option("--pipeline", help="Processing pipeline: nightly (the default), "
                          "incident or paper, or your own TOML (docs/PIPELINES.md); a logger mapping TOML (or osc / "
                          "vessel) given here maps the log's topics instead, as --logger does.")]
LoggerOpt = Annotated[str | None, typer.Option("--logger", help="Logger mapping TOML for the log's topics, or osc / "
                      "vessel. Default: recognised from the topics.")]
MethodOpt = Annotated[str, typer.Option(help="default (this project's method) or paper (the paper's, exactly).")]
ReportOpt = Annotated[bool | None, typer.Option(help="Write the PNG figures and the HTML report (of each log). "
                      "Default: as the processing pipeline says (yes for the shipped ones).", show_default=False)]
McapOpt = Annotated[bool | None, typer.Option(help="Write the annotated MCAP copy (of each log). Default for "
                    "analyze: as the processing pipeline says (yes for the shipped ones); for batch: no.",
                    show_default=False)]
WindStoreOpt = Annotated[Path | None, typer.Option("--wind-store", help="Folder of saved wind fits, one subfolder "
                         "per vessel: the vessel's last good fit there is the prior of a voyage's fit, and the "
                         "voyage's fit is added if good. For nightly runs.")]


@app.command()
def analyze(
    log: LogArg,
    vessel: VesselOpt = None,
    out: Annotated[Path, typer.Option("--out", "-o", help="Folder for the summary and reports.")] = Path("dpfdi-out"),
    method: MethodOpt = "default",
    pipeline: ProcessingOpt = None,
    logger: LoggerOpt = None,
    report: ReportOpt = None,
    mcap: McapOpt = None,
    wind_store: WindStoreOpt = None,
    from_: Annotated[str | None, typer.Option("--from", help="Judge only from this time: seconds since the log's "
                     "start or a UTC time (2026-12-14T03:12:00Z). The log around the window is calibrated on.")] = None,
    to: Annotated[str | None, typer.Option("--to", help="Judge only up to this time (as --from).")] = None,
    evidence: Annotated[Path | None, typer.Option("--evidence", help="Folder for the evidence bundle: the "
                        "resampled frame, per-window residuals, each episode's replayed trajectories (Parquet and "
                        "CSV), the wind fit and a README of columns and units.")] = None,
    baseline: Annotated[Path | None, typer.Option("--baseline", help="A saved wind fit (.windfit.json) of this "
                        "vessel to measure each thruster group's effectiveness against (thruster_health_baseline). "
                        "Default with --wind-store: the store's pinned baseline.windfit.json, else the vessel's "
                        "earliest good fit there.")] = None,
) -> None:
    """Detect and isolate thruster failures in one log.

    Writes into OUT: <stem>.summary.json (contract section 3), <stem>.windfit.json (the voyage's wind
    fit), <stem>.report.html with its PNG figures, and <stem>.annotated.mcap (the log plus the analysis
    under /dpfdi/, for Foxglove).

    Exit status: 0 no failure found, 1 failure found, 2 bad input or usage.
    """
    from .report.summary import verdict_text
    from .runner import analyze_file

    command = _command_line()
    processing, mapping = _pipelines(pipeline, logger)
    import sys

    from .runner import ANALYZE_STAGES

    # a bar of the stages on a terminal; nothing in a nightly job's log
    with _bar(sys.stderr, length=ANALYZE_STAGES, label=for_terminal(log.name), item_show_func=lambda s: s) as bar:
        started: list[str] = []

        def progress(stage: str) -> None:
            """The stage that starts now; the one before it is done."""
            if bar is not None:
                bar.current_item = stage  # shown by item_show_func at the next render
                bar.update(1 if started else 0)
                started.append(stage)

        result = _run(str(log), lambda: analyze_file(log, out, vessel, method, mapping, report, mcap, command,
                                                     wind_store, processing, (from_, to), evidence, progress,
                                                     baseline))
        if bar is not None:
            bar.current_item = "done"
            bar.update(ANALYZE_STAGES - len(started) + 1)
    typer.echo(for_terminal(verdict_text(result.summary)))
    typer.echo(for_terminal(f"summary: {result.summary_path}"))
    raise typer.Exit(EXIT_FAILURE_FOUND if result.summary["episodes"] else EXIT_OK)


@app.command()
def batch(
    inputs: Annotated[list[Path], typer.Argument(help="MCAP logs, or folders searched for *.mcap (never modified).")],
    out: Annotated[Path, typer.Option("--out", "-o", help="Folder for the results; each log's outputs go below it "
                                      "in the log's own folder structure.")] = Path("dpfdi-out"),
    vessel: VesselOpt = None,
    method: MethodOpt = "default",
    pipeline: ProcessingOpt = None,
    logger: LoggerOpt = None,
    report: ReportOpt = None,
    mcap: McapOpt = None,
    wind_store: WindStoreOpt = None,
    jobs: Annotated[int | None, typer.Option(help="Logs analysed in parallel (processes). Default: one per core, "
                                             "or 1 with --wind-store (name order).", min=1)] = None,
    vessels: Annotated[Path | None, typer.Option(help="A folder of vessel files: each log's is picked by the "
                                                 "vessels.toml patterns there, else the vessel the log names, else "
                                                 "its folder's name (README); a log with none is an error.")] = None,
    scheduler: Annotated[str | None, typer.Option(help="Run the logs on Dask distributed: 'local' starts a "
                                                  "LocalCluster of --jobs processes, tcp://HOST:8786 uses a running "
                                                  "scheduler (logs and --out must be paths every worker sees). "
                                                  "Needs pip install 'dpfdi-batch\\[dask]'.")] = None,
    time_limit: Annotated[float | None, typer.Option("--time-limit", min=0.001, help="Stop a log's analysis after "
                                                      "this many seconds and record it as that log's error (not "
                                                      "with --scheduler: Dask workers have their own).")] = None,
    force: Annotated[bool, typer.Option("--force", help="Analyse every log again, even one whose outputs are up "
                                        "to date (same input content, tool version and configuration).")] = False,
) -> None:
    """Analyse many logs, a nightly run over a fleet's logs: one bad log never stops the others.

    Writes each log's outputs as `analyze` does, then OUT/batch.json and OUT/batch.html, an index of every log
    with its status, episodes and warnings or error, linking to each report, and OUT/fleet.parquet and
    OUT/fleet.csv, one row per log; OUT/batch.log gets a line per log as it finishes (and so does the terminal
    when it is not one: a progress bar otherwise). A log whose outputs are up to date (same input sha256, tool
    version and configuration) is not analysed again unless --force: a run stopped half way finishes the rest
    when run again. With --jobs 1 (the default with --wind-store) the logs are analysed in name order, so each
    voyage can start from the fits of the ones before it.

    Exit status: 1 a failure found in some log, else 2 some log could not be analysed, else 0.
    """
    import time

    from .fleet.batch import default_workers, error_item, exit_status, plan, run_batch, write_index

    command = _command_line()
    started = time.strftime("%Y-%m-%d %H:%M:%S %Z")
    logs, skipped = _batch_inputs(inputs, out, vessel, vessels, time_limit, scheduler)
    processing, mapping = _pipelines(pipeline, logger)
    try:
        todo = plan(logs, out, vessel=vessel, method=method, pipeline=mapping, report=report, annotated=mcap,
                    wind_store=wind_store, command=command, vessels=vessels, time_limit_s=time_limit,
                    processing=processing)
        workers = default_workers(len(todo), wind_store) if jobs is None else jobs
        with _BatchLog(out / "batch.log", len(todo), command) as told:
            items = run_batch(todo, out, workers, progress=told, force=force, scheduler=scheduler)
            told.done(exit_status(items))
    except DpfdiError as err:
        raise _fail(err) from err
    items += [error_item(path, f"{path}: skipped, {why}") for path, why in skipped]
    index, page = write_index(out, items, command, started)
    _batch_result(items, out, index, page)
    raise typer.Exit(exit_status(items))


def _batch_inputs(inputs: list[Path], out: Path, vessel, vessels, time_limit, scheduler):
    """The logs to analyse and those passed over (each warned of), once the options are known to agree."""
    from .fleet.batch import find_logs
    from .runner import check_out_dir

    logs, skipped = find_logs(inputs)
    if not logs and not skipped:
        raise _fail(DpfdiError(f"no *.mcap found in {', '.join(str(i) for i in inputs)} (folders are searched "
                               "through their subfolders)"))
    try:
        check_out_dir(out)
    except DpfdiError as err:
        raise _fail(err) from err
    for path, why in skipped:
        typer.secho(for_terminal(f"warning: {path}: skipped, {why}"), fg=typer.colors.YELLOW, err=True)
    if vessel is not None and vessels is not None:
        raise _fail(DpfdiError("give --vessel (one file for every log) or --vessels (a folder), not both"))
    if time_limit is not None and scheduler is not None:
        raise _fail(DpfdiError("--time-limit works with the local process pool, not with --scheduler"))
    if vessels is not None and not vessels.is_dir():
        raise _fail(DpfdiError(f"{vessels}: --vessels is not a folder"))
    return logs, skipped


class _BatchLog:
    """The batch's progress: a bar on a terminal, else one line per log; and a line of OUT/batch.log either way.
    Called with each item as it finishes."""

    def __init__(self, path: Path, total: int, command: str) -> None:
        self.path, self.total, self.command, self.count = path, total, command, 0

    def __enter__(self) -> _BatchLog:
        import sys

        self.file = open(self.path, "a", encoding="utf-8")
        self._bar = _bar(sys.stdout, length=self.total, label=f"analysing {self.total} logs")
        self.bar = self._bar.__enter__()
        self._line(f"start: {self.total} logs; {self.command}")
        return self

    def __exit__(self, *exc) -> None:
        self._bar.__exit__(*exc)
        self.file.close()

    def _line(self, text: str) -> None:
        import time

        self.file.write(f"{time.strftime('%Y-%m-%dT%H:%M:%S')} {text}\n")
        self.file.flush()

    def __call__(self, item) -> None:
        self.count += 1
        from .fleet.batch import episode_text

        # an error names its log already; the verdict first, then the input's quality (never read as the vessel's)
        what = item.error or (f"{item.log}: " + ("; ".join(episode_text(e) for e in item.episodes)
                                                 if item.episodes else "no failure"))
        quality = "could not be analysed" if item.status == "error" else f"input {item.status}"
        line = for_terminal(f"[{self.count}/{self.total}] {what} ({quality}"
                            f"{', up to date' if item.skipped else ''}, {item.seconds:.1f} s)")
        self._line(line)
        if self.bar is not None:
            self.bar.update(1)
        else:
            typer.echo(line)

    def done(self, status: int) -> None:
        self._line(f"done: exit status {status}")


def _batch_result(items, out: Path, index: Path, page: Path) -> None:
    """Each log's line, how many were up to date, and where the index and the table are."""
    for it in items:
        found = f"{len(it.episodes)} episode(s)" if it.episodes else "no failure"
        warned = f", {len(it.warnings)} warning(s)" if it.warnings else ""
        # the verdict, then the input's quality in words: a bare "ok" beside a failure reads as the vessel's health
        typer.echo(for_terminal(it.error if it.error else f"{it.log}: {found} (input {it.status}{warned})"))
    skipped_n = sum(1 for it in items if it.skipped)
    if skipped_n:
        typer.echo(f"{skipped_n} of {len(items)} logs up to date from an earlier run, not analysed again "
                   "(--force redoes them)")
    typer.echo(for_terminal(f"index: {page} and {index}; table: {out / 'fleet.parquet'} and {out / 'fleet.csv'}"))


@app.command()
def inspect(log: LogArg, vessel: VesselOpt = None, pipeline: PipelineOpt = None) -> None:
    """Show what a log holds before analysing it: style, topics with rates and counts, duration, gaps, warnings."""
    from .inspection import describe

    typer.echo(_run(str(log), lambda: describe(log, vessel, pipeline)))


@app.command("fit-wind")
def fit_wind_cmd(
    log: LogArg,
    vessel: VesselOpt = None,
    pipeline: PipelineOpt = None,
    span: Annotated[float, typer.Option(help="Leading fault-free span to use, s (fit on 60 %, validate on 40 %).")]
    = 900.0,
    out: Annotated[Path | None, typer.Option("--out", "-o", help="Folder for <stem>.windfit.json.")] = None,
    store: Annotated[Path | None, typer.Option("--wind-store", help="Add the fit, if good, to this store of "
                     "wind fits (as `analyze --wind-store` reads it), e.g. from a trial in open water.")] = None,
    form: Annotated[str, typer.Option(help="Curve form: blendermann (his 5-parameter shape fitted by "
                                           "Gauss-Newton, what analyze uses) or fourier (a 5th-order series, "
                                           "what --method paper uses; see docs/BENCHMARKS.md).")]
    = "blendermann",
) -> None:
    """Identify the wind coefficient curves C_X, C_Y, C_N from a fault-free span and validate them."""
    from .inspection import wind_fit_report

    text = _run(str(log), lambda: wind_fit_report(log, vessel, pipeline, span, out, store, form))
    typer.echo(text)


# The simulator's commands come after the ones that read logs (typer lists commands as they are defined).
@app.command()
def simulate(
    scenario: Annotated[str, typer.Argument(help="Scenario TOML file, or the stem of a shipped scenario "
                                                 "(e.g. bow1_total).")],
    out: Annotated[Path, typer.Option("--out", "-o", help="MCAP file to write.")],
    style: Annotated[str, typer.Option(help="Log style: osc (simulator export) or vessel (DP logger).")] = "osc",
    duration: Annotated[float | None, typer.Option(help="Override the scenario's duration, s.")] = None,
    seed: Annotated[int | None, typer.Option(help="Override the scenario's seed.")] = None,
) -> None:
    """Simulate a DP scenario and write its log as MCAP (reproducible byte for byte for one seed)."""
    from .resources import scenario_path
    from .simulator import load_scenario, resolve_vessel, write_simulated_log

    try:
        path = Path(scenario)
        if not path.exists() and scenario_path(scenario).is_file():
            path = scenario_path(scenario)
        sc, text = load_scenario(path, duration_s=duration, seed=seed)
        vessel, vessel_text = resolve_vessel(sc.vessel, Path(scenario).parent)
        write_simulated_log(sc, text, vessel, vessel_text, out, style)
    except (DpfdiError, ValueError) as err:
        raise _fail(err) from None
    typer.echo(f"wrote {out} ({sc.duration_s:g} s of {sc.name}, {style} style)")


@app.command("make-samples")
def make_samples(
    out_dir: Annotated[Path, typer.Argument(help="Folder to write the sample logs into.")] = Path("sample_logs"),
) -> None:
    """Regenerate every sample log of `sample_logs/` from the shipped scenarios."""
    from .resources import scenario_path
    from .simulator import load_scenario, resolve_vessel, write_simulated_log
    from .simulator.samples import SAMPLES

    with typer.progressbar(SAMPLES, label="simulating") as bar:
        for s in bar:
            sc, text = load_scenario(scenario_path(s.scenario))
            vessel, vessel_text = resolve_vessel(sc.vessel)
            write_simulated_log(sc, text, vessel, vessel_text, out_dir / f"{s.stem}.mcap", s.style)
    typer.echo(f"wrote {len(SAMPLES)} logs to {out_dir}")


def main() -> None:
    app()


if __name__ == "__main__":  # python -m dpfdi_batch.cli, as well as python -m dpfdi_batch
    main()
