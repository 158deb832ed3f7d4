"""The evidence bundle (`analyze --evidence DIR`): the data behind every number of a run, as Parquet and CSV that
other tools open, with a README listing each file's columns and units."""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import polars as pl

from ..fdi.analysis import Analysis
from ..fdi.replay import Replay
from ..model.windstore import save_fit
from ..safetext import for_markdown
from .summary import summary_bytes

README = """# Evidence bundle of {input}

Written by dpfdi-batch {version} (`{command}`); the summary of the run is `summary.json` beside these files.
Times are seconds since the log's first message (`start_ns` = {start_ns} ns since the Unix epoch, UTC). Every
table is in Parquet and in CSV with the same columns.

## frame: the log on the analysis grid ({rate_hz:g} Hz){window}

| column | unit | what |
|---|---|---|
| log_time_ns | ns | log time of the grid point |
| t_s | s | time since the log's first message |
| x_m, y_m | m | position north and east |
| psi_rad | rad | heading, clockwise from north |
| u_mps, v_mps | m/s | surge and sway velocity (body axes) |
| r_radps | rad/s | yaw rate |
| wind_speed_mps | m/s | measured true wind speed |
| wind_from_rad | rad | direction the wind blows from, clockwise from north |
| thrust_<thruster>_n | N | commanded thrust of each thruster |
| angle_<thruster>_rad | rad | logged direction of thrust of an azimuth thruster (where logged) |
| setpoint_x_m, setpoint_y_m, setpoint_psi_rad | m, m, rad | the DP setpoint (where logged) |
| valid | - | false where a gap, a bad value or a missing topic makes the sample unusable |

## windows: every detection window

| column | unit | what |
|---|---|---|
| start_s, end_s | s | the window |
| residual_peak_m | m | largest residual of the healthy model in the window |
| ratio_peak | - | largest residual / alarm limit (over 1: an exceedance) |
| alarm | - | ratio_peak over 1 |
| bias_x_n, bias_y_n, bias_n_nm | N, N, N m | body-frame force (current, wave drift) the window's model carried |

The alarm limit at each time into a window is in `limit.csv` / `limit.parquet` (offset_s, limit_m).

## sequential: the sequential test of a thruster's loss, per sample (where the method runs it)

| column | unit | what |
|---|---|---|
| t_s | s | time since the log's first message |
| statistic | - | largest likelihood ratio of a loss, any thruster, any onset within the test's horizon |
| ratio | - | statistic / the test's alarm limit (over 1 where it rises: an alarm, if sooner than the windows') |
| thruster | - | the thruster that statistic is for (empty where no loss is evident) |
| onset_s | s | the onset it was found for |
| slow_statistic, slow_ratio | - | the same of the slow sequential test (low-passed, longer memory), where it runs |
| slow_thruster, slow_onset_s | -, s | ...its thruster and onset |

## replay: each episode's counterfactual replay from its onset

| column | unit | what |
|---|---|---|
| episode | - | 1-based, as in the summary |
| mode | - | healthy vessel, or the candidate failure |
| thruster | - | the candidate's failed thruster (empty for the healthy vessel) |
| thruster_effectiveness | - | share of its command the candidate's thruster delivers |
| probability | - | the isolation's probability of that thruster |
| t_s | s | time since the log's first message |
| x_m, y_m, psi_rad | m, m, rad | predicted pose |
| measured_x_m, measured_y_m, measured_psi_rad | m, m, rad | measured pose |
| residual_m | m | the method's residual of the prediction against the measurement |

## windfit.json

The voyage's wind fit: coefficients, their standard errors, the angles it covers, its validation (as
`<stem>.windfit.json` of the outputs).
"""


def write_evidence(folder: Path, analysis: Analysis, summary: dict, fit_doc: dict | None,
                   replays: list[Replay], command: str) -> list[str]:
    """Write the bundle into `folder` (created if needed) as a set: staged beside it, then moved in; returns the
    file names. Rows of the frame are those of the time window where one was given."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(dir=folder, prefix=".evidence-staging-"))
    try:
        names = _write(stage, analysis, summary, fit_doc, replays, command)
        for name in names:
            os.replace(stage / name, folder / name)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    return names


def _write(stage: Path, analysis: Analysis, summary: dict, fit_doc, replays, command) -> list[str]:
    voyage = analysis.voyage
    frame = voyage.frame
    window = ""
    if analysis.detect_between is not None:
        lo, hi = analysis.detect_between
        frame = frame.filter((pl.col("t_s") >= lo) & (pl.col("t_s") <= hi))
        window = f", the window {lo:.1f} s to {hi:.1f} s"
    tables = {"frame": frame, "windows": _windows(analysis), "limit": _limit(analysis),
              "replay": _replay_table(replays)}
    if analysis.calibration is not None and analysis.calibration.sequential_tests(analysis.method):
        tables["sequential"] = _sequential(analysis, frame["t_s"].to_numpy())
    names = []
    for key, table in tables.items():
        table.write_parquet(stage / f"{key}.parquet")
        table.write_csv(stage / f"{key}.csv")
        names += [f"{key}.parquet", f"{key}.csv"]
    (stage / "summary.json").write_bytes(summary_bytes(summary))
    names.append("summary.json")
    if fit_doc is not None:
        save_fit(stage / "windfit.json", fit_doc)  # as the outputs' <stem>.windfit.json
        names.append("windfit.json")
    (stage / "README.md").write_text(README.format(
        input=for_markdown(summary["input"]), version=summary["tool_version"], command=for_markdown(command),
        start_ns=summary["start_ns"], rate_hz=voyage.rate_hz, window=window))
    names.append("README.md")
    return names


def _windows(analysis: Analysis) -> pl.DataFrame:
    v, t = analysis.verdicts, analysis.voyage.t_s
    S = analysis.window_samples
    return pl.DataFrame({"start_s": t[v.starts], "end_s": t[np.minimum(v.starts + S - 1, len(t) - 1)],
                         "residual_peak_m": v.residual.max(axis=1), "ratio_peak": v.ratio_max,
                         "alarm": v.alarm, "bias_x_n": v.bias[:, 0], "bias_y_n": v.bias[:, 1],
                         "bias_n_nm": v.bias[:, 2]})


def _sequential(analysis: Analysis, t_s: np.ndarray) -> pl.DataFrame:
    """The sequential test's statistic at each sample of the frame (the window's, where one was given)."""
    cal, t = analysis.calibration, analysis.voyage.t_s
    rows = np.searchsorted(t, t_s)
    names = np.array(["", *analysis.voyage.vessel.names])
    columns = {"t_s": t[rows]}
    for name, ev, limit, _config in cal.sequential_tests(analysis.method):
        prefix = "" if name == "sequential test" else "slow_"
        columns.update({f"{prefix}statistic": ev.statistic[rows], f"{prefix}ratio": ev.statistic[rows] / limit,
                        f"{prefix}thruster": names[ev.thruster[rows] + 1], f"{prefix}onset_s": t[ev.onset[rows]]})
    return pl.DataFrame(columns)


def _limit(analysis: Analysis) -> pl.DataFrame:
    lim = analysis.threshold.limit
    return pl.DataFrame({"offset_s": np.arange(len(lim)) * analysis.voyage.dt, "limit_m": lim})


def _replay_table(replays: list[Replay]) -> pl.DataFrame:
    parts = []
    for rep in replays:
        H = len(rep.t_s)
        for m, label in enumerate(rep.labels):
            who = rep.thrusters[m]
            parts.append(pl.DataFrame({
                "episode": np.full(H, rep.episode), "mode": [label] * H, "thruster": [who or ""] * H,
                "thruster_effectiveness": np.full(H, rep.level[m]), "probability": np.full(H, rep.probability[m]),
                "t_s": rep.t_s, "x_m": rep.predicted[m, :, 0], "y_m": rep.predicted[m, :, 1],
                "psi_rad": rep.predicted[m, :, 2], "measured_x_m": rep.measured[:, 0],
                "measured_y_m": rep.measured[:, 1], "measured_psi_rad": rep.measured[:, 2],
                "residual_m": rep.residual[m]}))
    if not parts:
        return pl.DataFrame(schema={"episode": pl.Int64, "mode": pl.String, "thruster": pl.String,
                                    "thruster_effectiveness": pl.Float64, "probability": pl.Float64,
                                    "t_s": pl.Float64, "x_m": pl.Float64, "y_m": pl.Float64, "psi_rad": pl.Float64,
                                    "measured_x_m": pl.Float64, "measured_y_m": pl.Float64,
                                    "measured_psi_rad": pl.Float64, "residual_m": pl.Float64})
    return pl.concat(parts)
