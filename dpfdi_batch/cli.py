"""The `dpfdi-batch` command line: thin commands that check arguments, call the library and turn its
errors into one readable line and an exit code."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .errors import DpfdiError

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Find thruster failures in DP vessel logs (MCAP), name the thruster and show the evidence.")

EXIT_OK, EXIT_FAILURE_FOUND, EXIT_BAD_INPUT = 0, 1, 2


def _fail(err: Exception) -> typer.Exit:
    typer.secho(f"error: {err}", fg=typer.colors.RED, err=True)
    return typer.Exit(EXIT_BAD_INPUT)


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


def _run(label: str, fn):
    """Call the library; its errors become one line and exit code 2, never a traceback."""
    try:
        return fn()
    except DpfdiError as err:
        raise _fail(err) from None
    except Exception as err:
        raise _fail(RuntimeError(f"{label}: internal error ({type(err).__name__}: {err}); please report it")) from None


LogArg = Annotated[Path, typer.Argument(help="MCAP log to read (never modified).")]
VesselOpt = Annotated[Path | None, typer.Option("--vessel", help="Vessel TOML file (contract section 2). "
                      "Default: the vessel attached to the log, else the paper's OSV-83.")]
PipelineOpt = Annotated[str | None, typer.Option("--pipeline", help="Pipeline TOML mapping the log's topics, or "
                        "osc / vessel. Default: recognised from the topics.")]


@app.command()
def analyze(
    log: LogArg,
    vessel: VesselOpt = None,
    out: Annotated[Path, typer.Option("--out", "-o", help="Folder for the summary and reports.")] = Path("dpfdi-out"),
    method: Annotated[str, typer.Option(help="default (this project's method) or paper (the paper's, exactly).")]
    = "default",
    pipeline: PipelineOpt = None,
    report: Annotated[bool, typer.Option(help="Write the PNG figures and the HTML report.")] = True,
    mcap: Annotated[bool, typer.Option(help="Write the annotated MCAP copy of the log.")] = True,
    wind_store: Annotated[Path | None, typer.Option("--wind-store", help="Folder of saved wind fits, one "
                          "subfolder per vessel: the vessel's last good fit there is the prior of this voyage's "
                          "fit, and this voyage's fit is added if good. For nightly runs.")] = None,
) -> None:
    """Detect and isolate thruster failures in one log.

    Writes into OUT: <stem>.summary.json (contract section 3), <stem>.windfit.json (the voyage's wind
    fit), <stem>.report.html with its PNG figures, and <stem>.annotated.mcap (the log plus the analysis
    under /dpfdi/, for Foxglove).

    Exit status: 0 no failure found, 1 failure found, 2 bad input or usage.
    """
    import shlex
    import sys

    from .runner import analyze_file
    from .summary import verdict_text

    command = shlex.join(["dpfdi-batch", *sys.argv[1:]])
    result = _run(str(log), lambda: analyze_file(log, out, vessel, method, pipeline, report, mcap, command,
                                                                   wind_store))
    typer.echo(verdict_text(result.summary))
    typer.echo(f"summary: {result.summary_path}")
    raise typer.Exit(EXIT_FAILURE_FOUND if result.summary["episodes"] else EXIT_OK)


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
) -> None:
    """Identify the wind coefficient curves C_X, C_Y, C_N from a fault-free span and validate them."""
    from .inspection import wind_fit_report

    text = _run(str(log), lambda: wind_fit_report(log, vessel, pipeline, span, out, store))
    typer.echo(text)


def main() -> None:
    app()
