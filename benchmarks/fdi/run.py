"""FDI quality benchmark: simulate the scenario matrix, analyse every log with each method and score it.

    python -m benchmarks.fdi.run --subset ci      # minutes; what CI runs
    python -m benchmarks.fdi.run --subset full    # the tables of docs/BENCHMARKS.md

Logs are cached in benchmarks/data/fdi/ (regenerated when missing); results go to
benchmarks/results/fdi-<subset>.json and a markdown report docs/benchmarks/fdi-<subset>.md.
"""

from __future__ import annotations

import argparse
import functools
import hashlib
import json
import multiprocessing
import re
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from dpfdi_batch.errors import DpfdiError
from dpfdi_batch.evaluation import (
    CaseResult,
    Metrics,
    TrueFailure,
    fault_free_seconds,
    first_excursion,
    held_within,
    match,
    off_setpoint,
    reliability,
)
from dpfdi_batch.fdi.analysis import analyze_voyage
from dpfdi_batch.fdi.methods import METHODS
from dpfdi_batch.ingest import build_voyage
from dpfdi_batch.logio import read_log
from dpfdi_batch.report.summary import build_summary
from dpfdi_batch.simulator import parse_scenario, resolve_vessel, write_simulated_log

from .matrix import SUBSETS, Case, matrix

ROOT = Path(__file__).resolve().parents[2]
# Today's default without the sequential test of a loss: what that test adds.
NO_GLR = replace(METHODS["default"], glr_ratio=0.0, name="default, no sequential test")
# The default of 2026-12-15 from its seventh change until its eighth (the sequential test's drift memory 60 s, its limit
# 6 x median); from its sixth change (the sequential test joined the windows) until its seventh (an episode that stands
# ends only where the failure fits no better than the healthy model); and the sixth without the test, the default
# until then. Every variant measured before the eighth derives from one of them, so that running one again measures
# what its results file says (with alarms dated since the eighth when the data they rest on is in).
SEVENTH_DEFAULT = replace(METHODS["default"], glr_memory_s=60.0, glr_ratio=6.0,
                          name="default, sequential test memory 60 s, ratio 6")
SIXTH_DEFAULT = replace(SEVENTH_DEFAULT, standing_back_ratio=0.0, name="default until the seventh change")
WINDOWS_DEFAULT = replace(SIXTH_DEFAULT, glr_ratio=0.0, name="default, no sequential test")
SWEEP = {
    **{f"paper k={k:g}": replace(METHODS["paper"], k=k, name=f"paper k={k:g}") for k in (1.0, 3.0, 10.0)},
    **{f"default margin={m:g}": replace(WINDOWS_DEFAULT, envelope_margin=m, name=f"default margin={m:g}")
       for m in (1.25, 1.5, 2.0, 2.5)},
    **{f"default bias memory={m:g} s": replace(WINDOWS_DEFAULT, bias_memory_s=m,
                                               name=f"default bias memory={m:g} s") for m in (150.0, 600.0)},
    **{f"default min explained={e:g}": replace(WINDOWS_DEFAULT, min_explained=e,
                                               name=f"default min explained={e:g}") for e in (0.6, 0.7)},
    **{f"default cusum alarms last {d:g} s": replace(WINDOWS_DEFAULT, cusum_min_duration_s=d,
                                                     name=f"default cusum alarms last {d:g} s") for d in (60.0, 120.0)},
}


ABLATION = {
    "default, no wind model": replace(METHODS["default"], wind_model="none", name="default, no wind model"),
    "default, true wind curves": replace(METHODS["default"], wind_model="true", name="default, true wind curves"),
    "paper, true wind curves": replace(METHODS["paper"], wind_model="true", name="paper, true wind curves"),
    "default, no second-failure search": replace(METHODS["default"], later_failures=False,
                                                 name="default, no second-failure search"),
    "default, Blendermann-form fit": replace(METHODS["default"], name="default, Blendermann-form fit",
                                             wind=replace(METHODS["default"].wind, form="blendermann")),
    "default, prior when the fit is untrusted": replace(METHODS["default"], untrusted_fit="prior",
                                                        name="default, prior when the fit is untrusted"),
}


# The default until an episode had to outlast a window (the third change of 2026-12-15; its isolation then took an
# episode's first 6 windows only, as before the fourth), until its episodes could end unsettled (the second), and
# until the first (a Fourier-form wind fit, min_explained 0.5), from which the candidates measured before then derive;
# all of them judged a thruster back in any window (back_min_signature 0, the default until 2026-12-15's fifth change).
_ANY_LENGTH = replace(WINDOWS_DEFAULT, min_duration_s=0.0, episode_isolation_windows=0, back_min_signature=0.0,
                      name="default, episodes of any length")
_SETTLED = replace(_ANY_LENGTH, end_unsettled=False, name="default, ends only once settled")
_FOURIER = replace(_SETTLED, wind=replace(METHODS["default"].wind, form="fourier"), min_explained=0.5,
                   name="default, Fourier-form fit")
# The configuration of the default before issue 11 (a leading 1200 s taken as fault-free, 120 s windows every 30 s),
# run with today's code: its detection time, bias freeze and candidate resumption are today's.
_D = replace(_FOURIER, calibration="leading", envelope_median_ratio=0.0, window_s=120.0, step_s=30.0,
             envelope_margin=1.75, end_after_clean_windows=3, back_ratio=0.0, bias_least_s=0.0, bias_short_margin=0.0,
             later_unless_back=False, name="default until 2026-12-14")
# Options measured for issue 11 (no fault-free start assumed, faster detection), chosen on the `tune` seeds.
CANDIDATES = {
    "default, episodes of any length": _ANY_LENGTH,  # the default until 2026-12-15, its third change
    "default, confirmed at the end": replace(_ANY_LENGTH, confirm_final=True, name="default, confirmed at the end"),
    "default, both end checks": replace(WINDOWS_DEFAULT, min_duration_s=60.0, confirm_final=True,
                                        name="default, both end checks"),
    # 60 s: the default for a few hours of 2026-12-15 (and the incident pipeline's since); 240 s: the default since
    **{f"default, episodes of {d:g} s": replace(METHODS["default"], min_duration_s=d,
                                               name=f"default, episodes of {d:g} s") for d in (60.0, 120.0, 180.0)},
    "default, ends only once settled": _SETTLED,
    "default, ends unsettled": replace(_ANY_LENGTH, name="default, ends unsettled"),  # the default from then
    "default until 2026-12-14": _D,
    "default until 2026-12-22": replace(METHODS["default"], slow_glr_ratio=0.0, evidence_needs_group=False,
                                        name="default until 2026-12-22"),
    "default until 2026-12-25": replace(METHODS["default"], evidence_needs_group=False,
                                        name="default until 2026-12-25"),
    "default, Fourier-form fit": _FOURIER,  # the default until 2026-12-15
    "default, Blendermann-form fit, min explained=0.5": replace(
        _SETTLED, min_explained=0.5, name="default, Blendermann-form fit, min explained=0.5"),
    "default, gains rejected": replace(_FOURIER, name="default, gains rejected"),  # the default since
    "default, gains not rejected": replace(_FOURIER, gain_grid=(), name="default, gains not rejected"),
    "whole-log calibration": replace(_D, calibration="whole", name="whole-log calibration"),
    "whole, 10 s step": replace(_D, calibration="whole", step_s=10.0, name="whole, 10 s step"),
    "whole, 60 s windows, 10 s step": replace(_D, calibration="whole", step_s=10.0, window_s=60.0,
                                              name="whole, 60 s windows, 10 s step"),
    "whole, 30 s windows, 10 s step": replace(_D, calibration="whole", step_s=10.0, window_s=30.0,
                                              name="whole, 30 s windows, 10 s step"),
    "whole robust": replace(_D, calibration="whole", envelope_median_ratio=2.5, name="whole robust"),
    "whole robust, 60 s windows, 10 s step": replace(_D, calibration="whole", envelope_median_ratio=2.5, step_s=10.0,
                                                     window_s=60.0, name="whole robust, 60 s windows, 10 s step"),
    "whole robust, 30 s windows, 10 s step": replace(_D, calibration="whole", envelope_median_ratio=2.5, step_s=10.0,
                                                     window_s=30.0, name="whole robust, 30 s windows, 10 s step"),
    "whole robust, 120 s windows, 10 s step": replace(_D, calibration="whole", envelope_median_ratio=2.5,
                                                      step_s=10.0, name="whole robust, 120 s windows, 10 s step"),
    "whole robust, 120 s windows, 20 s step": replace(_D, calibration="whole", envelope_median_ratio=2.5,
                                                      step_s=20.0, name="whole robust, 120 s windows, 20 s step"),
    "whole robust, 90 s windows, 10 s step": replace(_D, calibration="whole", envelope_median_ratio=2.5,
                                                     step_s=10.0, window_s=90.0,
                                                     name="whole robust, 90 s windows, 10 s step"),
    **{f"default model_error={e:g}": replace(_FOURIER, model_error=e, name=f"default model_error={e:g}")
       for e in (0.1, 0.25)},
    # measured before the short-past rules and later_unless_back were the default (fdi-tune-least/short.json), so
    # pinned to what the default then was; the short margins then also set the threshold on the first windows
    **{f"default bias least={m:g} s": replace(_FOURIER, bias_least_s=m, bias_short_margin=0.0,
                                              later_unless_back=False, name=f"default bias least={m:g} s")
       for m in (60.0, 120.0)},
    **{f"default bias least=60 s, short margin={b:g}": replace(
        _FOURIER, bias_least_s=60.0, bias_short_margin=b, later_unless_back=False,
        name=f"default bias least=60 s, short margin={b:g}") for b in (0.5, 1.0, 2.0)},
    "default, no second failure where the first is back": replace(
        _FOURIER, later_unless_back=True, name="default, no second failure where the first is back"),
    **{f"default cusum reference={r:g}": replace(_FOURIER, cusum_reference=r,
                                                 name=f"default cusum reference={r:g}") for r in (0.65, 0.8)},
    **{f"default cusum limit={c:g}": replace(_FOURIER, cusum_limit=c, name=f"default cusum limit={c:g}")
       for c in (0.2, 0.5)},
    # the default until the fourth change of 2026-12-15 (its isolation reported on up to 60 of an episode's windows)
    "default, episode isolated on its first 6 windows": replace(
        WINDOWS_DEFAULT, episode_isolation_windows=0, back_min_signature=0.0,
        name="default, episode isolated on its first 6 windows"),
    "default, episode isolated on up to 30 windows": replace(
        WINDOWS_DEFAULT, episode_isolation_windows=30, back_min_signature=0.0,
        name="default, episode isolated on up to 30 windows"),
    # the default until the fifth change of 2026-12-15: a thruster judged back in any window, however little the
    # failure would have shown there
    "default, back in any window": replace(WINDOWS_DEFAULT, back_min_signature=0.0,
                                           name="default, back in any window"),
    **{f"default, back where the failure shows {q:g}": replace(
        WINDOWS_DEFAULT, back_min_signature=q, name=f"default, back where the failure shows {q:g}")
       for q in (0.5, 1.0)},
    # a sequential test of each thruster's loss on the equation error (fdi/glr.py) beside the windows; 6: the default
    # since 2026-12-15's sixth change
    "default, no sequential test": NO_GLR,
    **{f"default, sequential test {r:g}": replace(SIXTH_DEFAULT, glr_ratio=r,
                                                  name=f"default, sequential test {r:g}")
       for r in (4.0, 5.0, 6.0, 8.0)},
    "default, sequential test 6, memory 120 s": replace(SIXTH_DEFAULT, glr_ratio=6.0, glr_memory_s=120.0,
                                                        name="default, sequential test 6, memory 120 s"),
    # the episode's end: a window counts towards the thruster's return where the isolated failure fits it no better
    # than this share of the healthy model's misfit (0.8 the default, set by hand on the sample logs); measured
    # (fdi-tune-back-ratio.json) while standing episodes took the same ratio
    **{f"default, back ratio {b:g}": replace(SIXTH_DEFAULT, back_ratio=b,
                                             name=f"default, back ratio {b:g}")
       for b in (1.0, 1.25)},
    # an episode that stands ends only where the failure fits no better than this share of the healthy model's
    # misfit; 1: the default since 2026-12-15's seventh change, 0.8 (back_ratio, as a passing alarm) before it
    **{f"default, standing back ratio {b:g}": replace(SEVENTH_DEFAULT, standing_back_ratio=b,
                                                      name=f"default, standing back ratio {b:g}")
       for b in (0.8, 1.0, 1.25)},
    # the sequential test's drift memory and limit: 20 s and 4.5 x median the default since 2026-12-15's eighth change
    # (the memory chosen on the tuning seeds, fdi-tune-glr-memory*.json, whose rule took 4; raised to 4.5 after the
    # reporting seeds' false alarms), 60 s and 6 before it. A shorter memory tracks the drift closer and leaves a
    # loss's onset the sharp change it is, at a lower limit for the same false alarms.
    "default, sequential test memory 60 s, ratio 6": SEVENTH_DEFAULT,
    **{f"default, sequential test memory {m:g} s, ratio {r:g}": replace(
        METHODS["default"], glr_memory_s=m, glr_ratio=r, name=f"default, sequential test memory {m:g} s, ratio {r:g}")
       for m, r in ((15.0, 4.0), (20.0, 4.0), (20.0, 4.5), (20.0, 5.0), (25.0, 4.5), (30.0, 5.5))},
    # issue 34: the bias memory learnt per voyage (the drift's own time scale) among these candidates
    **{(nm := f"default, bias memory learnt from {', '.join(f'{m:g}' for m in ms)} s"): replace(
        METHODS["default"], bias_memories=ms, name=nm)
       for ms in ((300.0, 600.0, 900.0, 1800.0), (150.0, 300.0, 600.0, 900.0, 1800.0))},
    "default, bias memory learnt, confirmed on its final span": replace(
        METHODS["default"], bias_memories=(300.0, 600.0, 900.0, 1800.0), confirm_final=True,
        name="default, bias memory learnt, confirmed on its final span"),
    # issue 34: the sequential test with a drift memory long enough to hold a lasting loss's evidence against a
    # hull's slow wave drift, and the equation error low-passed past the wave periods before it (first-order loads)
    **{(nm := f"default, sequential test memory {m:g} s, low-passed {sm:g} s, ratio {r:g}"): replace(
        METHODS["default"], glr_memory_s=m, glr_smooth_s=sm, glr_ratio=r, name=nm)
       for m, sm, r in ((300.0, 30.0, 8.0), (300.0, 30.0, 12.0), (300.0, 30.0, 16.0), (120.0, 30.0, 8.0),
                        (300.0, 0.0, 8.0), (600.0, 30.0, 10.0), (120.0, 30.0, 10.0), (60.0, 30.0, 8.0),
                        (180.0, 30.0, 8.0))},
    # issue 34: the fast test kept for calm water and a second, low-passed one beside it for seas
    **{(nm := f"default, slow sequential test memory {m:g} s, low-passed {sm:g} s, ratio {r:g}"): replace(
        METHODS["default"], slow_glr_ratio=r, slow_glr_memory_s=m, slow_glr_smooth_s=sm, name=nm)
       for m, sm, r in ((120.0, 30.0, 10.0), (120.0, 30.0, 8.0))},
    # issue 34: a confirmed alarm during which the vessel went 3 m or 3 deg off station is an episode however short
    "default, excursion episodes": replace(METHODS["default"], excursion_episodes=True,
                                           name="default, excursion episodes"),
    # issue 34: an alarm of the windows' accumulated evidence alone stands only where its isolation decides a group
    "default, evidence needs a group": replace(METHODS["default"], evidence_needs_group=True,
                                               name="default, evidence needs a group"),
    # issue 34: the slow wave drift learnt from the log's wave-frequency motion, an input of the model
    **{(nm := f"default, wave drift learnt (R^2 {r:g})"): replace(
        METHODS["default"], wave_drift=True, wave_drift_min_r2=r, name=nm) for r in (0.1, 0.3, 0.5)},
    **{(nm := f"default, wave drift learnt (R^2 {r:g}), sequential test ratios {a:g} and {b:g}"): replace(
        METHODS["default"], wave_drift=True, wave_drift_min_r2=r, glr_ratio=a, slow_glr_ratio=b, name=nm)
       for r, a, b in ((0.3, 5.5, 13.0), (0.5, 5.5, 13.0))},
    "default, wave drift learnt in surge (R^2 0.5)": replace(
        METHODS["default"], wave_drift=True, wave_drift_min_r2=0.5, wave_drift_axes=(True, False, False),
        name="default, wave drift learnt in surge (R^2 0.5)"),
    "default, wave drift learnt in surge (R^2 0.5), sequential test ratios 5.5 and 13": replace(
        METHODS["default"], wave_drift=True, wave_drift_min_r2=0.5, wave_drift_axes=(True, False, False),
        glr_ratio=5.5, slow_glr_ratio=13.0, name="default, wave drift learnt in surge (R^2 0.5), sequential test "
        "ratios 5.5 and 13"),
    "default, wave drift learnt in surge (R^2 0.5), its logs' sequential test ratios 5.5 and 13": replace(
        METHODS["default"], wave_drift=True, wave_drift_min_r2=0.5, wave_drift_axes=(True, False, False),
        wave_drift_glr_ratios=(5.5, 13.0),
        name="default, wave drift learnt in surge (R^2 0.5), its logs' sequential test ratios 5.5 and 13"),
    "default, sequential test ratios 5.5 and 13": replace(  # the control of the one above: no wave drift
        METHODS["default"], glr_ratio=5.5, slow_glr_ratio=13.0, name="default, sequential test ratios 5.5 and 13"),
    "leading, 30 s windows, 10 s step": replace(_D, step_s=10.0, window_s=30.0,
                                                name="leading, 30 s windows, 10 s step"),
    "leading, 60 s windows, 10 s step": replace(_D, step_s=10.0, window_s=60.0,
                                                name="leading, 60 s windows, 10 s step"),
}


def excursion_episodes(t, eta, setpoint) -> list[dict]:
    """The DP position/heading warning as a detector: an episode each time 3 m or 3 deg is crossed."""
    over = off_setpoint(eta, setpoint)
    starts = np.flatnonzero(np.diff(np.concatenate([[0], over.astype(int)])) == 1)
    return [{"detected_at_s": float(t[i]), "thruster": None, "group": None, "probabilities": {},
             "effectiveness": None} for i in starts]


def _setpoint_on_grid(raw, voyage) -> np.ndarray:
    sp = raw.topics.get("/dp/setpoint")
    if sp is None:
        return np.zeros((voyage.frame.height, 3))
    t = (np.sort(sp.log_time_ns) - voyage.start_ns) / 1e9
    idx = np.clip(np.searchsorted(t, voyage.t_s, side="right") - 1, 0, len(t) - 1)
    return sp.frame.select("x", "y", "psi").to_numpy()[np.argsort(sp.log_time_ns, kind="stable")][idx]


OUTSIDE_VESSELS = ROOT / "benchmarks" / "outside" / "vessels"


def vessel_of(ref: str) -> tuple:
    """A case's vessel and its file's text: a shipped vessel by name, or an outside hull's vessel file."""
    outside = OUTSIDE_VESSELS / f"{ref}.toml"
    return resolve_vessel(str(outside) if outside.is_file() else ref)


@dataclass(frozen=True)
class OutsideTruth:
    """What scoring reads of an outside case's truth (the project's own cases have their Scenario)."""

    doc: dict

    def thrust_factor_array(self, n_thrusters: int) -> np.ndarray:
        return np.asarray(self.doc["thrust_factors"], dtype=float)

    def wind_curve(self, frontal_area_m2: float, lateral_area_m2: float):
        return None  # not Blendermann's form: the 'true wind' ablation does not apply


def case_truth(case: Case):
    """The case's scenario (the project's simulator) or its outside truth."""
    return OutsideTruth(case.doc) if case.doc.get("outside") else parse_scenario(case.doc, case.name)


SIMULATOR_SOURCES = {"project": ROOT / "dpfdi_batch" / "simulator", "outside": ROOT / "benchmarks" / "outside"}


@functools.cache
def simulator_sha256(which: str) -> str:
    """sha256 over the source files of a simulator (the project's, or the outside one), in name order."""
    h = hashlib.sha256()
    for path in sorted(SIMULATOR_SOURCES[which].glob("*.py")):
        h.update(path.name.encode() + b"\0" + path.read_bytes())
    return h.hexdigest()


def provenance(methods: dict) -> dict:
    """What a results file was made with: the commit (marked dirty when the work tree differs from it), the tool's
    version, each method's configuration hash and each simulator's source hash."""
    from dpfdi_batch import __version__

    def git(*args) -> str:
        import subprocess

        out = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True)
        return out.stdout.strip() if out.returncode == 0 else ""

    commit = git("rev-parse", "HEAD") or "unknown"
    dirty = bool(git("status", "--porcelain", "--untracked-files=no"))
    return {"commit": commit + ("-dirty" if dirty else ""), "tool_version": __version__,
            "methods_sha256": {m: hashlib.sha256(json.dumps(asdict(c), sort_keys=True, default=str).encode())
                               .hexdigest() for m, c in methods.items()},
            "simulators_sha256": {w: simulator_sha256(w) for w in SIMULATOR_SOURCES}}


def case_log(case: Case, data_dir: Path) -> Path:
    """The case's log in the cache, simulated first if missing; the case and its simulator's source are in the
    name, so a changed case, or a changed simulator, is simulated again."""
    which = "outside" if case.doc.get("outside") else "project"
    digest = hashlib.sha1((json.dumps(case.doc, sort_keys=True) + simulator_sha256(which)).encode()).hexdigest()[:10]
    path = data_dir / f"{case.name}-{digest}.mcap"
    if not path.exists() and case.doc.get("outside"):
        from benchmarks.outside.cases import write_case  # needs MCSimPython (the bench extra)

        write_case(case.doc, path)
    elif not path.exists():
        vessel, vessel_text = resolve_vessel(case.vessel)
        write_simulated_log(parse_scenario(case.doc, case.name), json.dumps(case.doc), vessel, vessel_text, path)
    return path


DATA_DIR = ROOT / "benchmarks" / "data" / "fdi"


def write_probe_results(name: str, doc: dict) -> int:
    """A probe's results written to benchmarks/results/<name>, its rows printed a line each; the exit status."""
    (ROOT / "benchmarks" / "results" / name).write_text(json.dumps(doc, indent=1))
    for r in doc["rows"]:
        print(json.dumps(r))
    return 0


def load_case(case: Case, data_dir: Path = DATA_DIR):
    """A case's vessel, scenario and voyage (its log simulated first if missing): what every probe of the matrix
    starts from."""
    vessel, _ = vessel_of(case.vessel)
    return vessel, case_truth(case), build_voyage(read_log(case_log(case, data_dir)), vessel)


LOAD_BINS = (0.05, 0.15, 0.30)  # share of the failed thruster's rating it was commanded
LOST_FORCE_BINS_KN = (10.0, 30.0, 100.0)


def _bin(x: float | None, edges, unit: str) -> str:
    if x is None:
        return "-"
    lo = max([e for e in edges if e <= x], default=None)
    hi = min([e for e in edges if e > x], default=None)
    if lo is None:
        return f"< {hi:g}{unit}"
    return f">= {lo:g}{unit}" if hi is None else f"{lo:g}-{hi:g}{unit}"


LOAD_SPAN_S = 600.0  # a failure's load: its thruster's mean |command| over this span before onset (after it the DP
# winds a failed thruster's command up, which counted low-load failures as loaded); a log that begins with the
# failure has no span before it and takes its first LOAD_SPAN_S
LOAD_DEFINITION = f"mean |command| over the {LOAD_SPAN_S:.0f} s before onset"  # recorded in each results file's meta
AFTER_SPAN_S = 60.0  # `load_after`: the definition before 2026-12-25 (the 60 s after onset), kept beside it


def _mean_command(thrust: np.ndarray, t: np.ndarray, start: float, end: float, j: int) -> tuple[float, float] | None:
    """Thruster j's mean |command| and all thrusters' summed over [start, end), or None with no sample there."""
    on = (t >= start) & (t < end)
    if not on.any():
        return None
    return float(np.nanmean(thrust[on, j])), float(np.nanmean(thrust[on].sum(axis=1)))


def true_failures(case: Case, vessel, sc, voyage) -> tuple[TrueFailure, ...]:
    """The case's failures with what they took away: load (over LOAD_SPAN_S before onset) and the force its command
    there lost, measured on the commands in the log; effectiveness of the command, the true thrust factor included."""
    groups = dict(zip(vessel.names, vessel.groups, strict=True))
    factor = sc.thrust_factor_array(len(vessel.names))
    thrust, t = np.abs(voyage.thrust), voyage.t_s
    out = []
    for f in case.doc["failures"]:
        j, onset = vessel.names.index(f["thruster"]), f["onset_s"]
        from_start = onset <= 0.0
        span = (t[0], t[0] + LOAD_SPAN_S) if from_start else (onset - LOAD_SPAN_S, onset)
        cmd, used = _mean_command(thrust, t, *span, j) or (None, None)
        after = _mean_command(thrust, t, onset, onset + AFTER_SPAN_S, j)
        eff = f.get("effectiveness", 0.0) * factor[j]
        lost = None if cmd is None else cmd * max(0.0, 1.0 - eff)
        rating = vessel.max_thrust_n[j]
        out.append(TrueFailure(f["thruster"], groups[f["thruster"]], onset, f.get("end_s"), eff,
                               None if cmd is None else cmd / rating, lost,
                               None if lost is None or not used else lost / used, from_start,
                               None if after is None else after[0] / rating))
    return tuple(out)


def true_health(case: Case, names, t: np.ndarray) -> np.ndarray:
    """Each thruster's share of its command delivered, averaged over the log, relative to its healthy thrust (the
    hull's own thrust factor left out: no log can tell it from the vessel file's rating)."""
    eff = np.ones((len(t), len(names)))
    for f in case.doc["failures"]:
        on = (t >= f["onset_s"]) & (t < f.get("end_s", np.inf))
        eff[on, names.index(f["thruster"])] = f.get("effectiveness", 0.0)
    return eff.mean(axis=0)


def _health(summary: dict, truth: np.ndarray, names) -> dict | None:
    got = summary.get("thruster_health")
    if not got:
        return None
    return {nm: {"estimate": got[nm]["effectiveness"], "truth": round(float(truth[j]), 4), "load": got[nm]["load"]}
            for j, nm in enumerate(names)}


def run_case(case: Case, data_dir: Path, methods: dict) -> list[dict]:
    path = case_log(case, data_dir)
    vessel, _ = vessel_of(case.vessel)
    sc = case_truth(case)
    raw = read_log(path)
    voyage = build_voyage(raw, vessel)
    groups = dict(zip(vessel.names, vessel.groups, strict=True))
    failures = true_failures(case, vessel, sc, voyage)
    condition = dict(case.condition)
    if failures and not failures[0].from_start:
        condition["load"] = _bin(failures[0].load, LOAD_BINS, "")
        condition["lost force"] = _bin(None if failures[0].lost_force_n is None else failures[0].lost_force_n / 1e3,
                                       LOST_FORCE_BINS_KN, " kN")
    setpoint = _setpoint_on_grid(raw, voyage)
    exc = tuple(first_excursion(voyage.t_s, voyage.eta, setpoint, f.onset_s) for f in failures)
    held = tuple(held_within(voyage.t_s, voyage.eta, setpoint, f.onset_s) for f in failures)
    hours = voyage.duration_s / 3600.0
    ff_hours = fault_free_seconds(failures, voyage.duration_s) / 3600.0
    out = []
    health_truth = true_health(case, list(vessel.names), voyage.t_s)
    truth_curve = sc.wind_curve(vessel.frontal_area_m2, vessel.lateral_area_m2)
    for name, cfg in methods.items():
        error, health = None, None
        try:
            curve = truth_curve if cfg.wind_model == "true" else None
            summary = build_summary(analyze_voyage(voyage, cfg, curve), path.name, "benchmark")
            episodes = [{**e, "groups": groups} for e in summary["episodes"]]
            transients = [{**e, "groups": groups} for e in summary["transients"]]
            health = _health(summary, health_truth, vessel.names)
        except DpfdiError as err:
            print(f"{case.name} {name}: {err}", file=sys.stderr)
            episodes, transients, error = [], [], str(err)
        matched, false, repeats = match(episodes, failures)
        short, short_false, _ = match(transients, failures)
        out.append(asdict(CaseResult(case.name, name, condition, hours, failures, tuple(matched), false, exc,
                                     repeats, ff_hours, error, health, tuple(short), short_false, held)))
    matched, false, repeats = match(excursion_episodes(voyage.t_s, voyage.eta, setpoint), failures)
    out.append(asdict(CaseResult(case.name, "dp warning 3 m/3 deg", condition, hours, failures,
                                 tuple(matched), false, exc, repeats, ff_hours, held_s=held)))
    return out


def _result(d: dict) -> CaseResult:
    return CaseResult(d["case"], d["method"], d["condition"], d["hours"],
                      tuple(TrueFailure(**f) for f in d["failures"]), tuple(d["matched"]), d["false_alarms"],
                      tuple(d["excursion_s"]), d["repeats"], d.get("fault_free_hours"), d.get("error"),
                      d.get("health"), tuple(d.get("transients", ())), d.get("transient_alarms", 0),
                      tuple(d.get("held_s", ())))


def replace_failures(r: CaseResult, keep: list[int]) -> CaseResult:
    """The case with only the failures `keep` (and no fault-free time or false alarms): for per-failure tables."""
    return replace(r, failures=tuple(r.failures[i] for i in keep), matched=tuple(r.matched[i] for i in keep),
                   excursion_s=tuple(r.excursion_s[i] for i in keep if i < len(r.excursion_s)), false_alarms=0,
                   repeats=0, fault_free_hours=0.0, error=None)


def aggregate(results: list[dict]) -> dict:
    """Tables: overall per method, per condition, calibration and confusion."""
    rs = [_result(d) for d in results]
    methods = list(dict.fromkeys(r.method for r in rs))
    tables: dict = {"overall": [], "by_condition": {}, "reliability": {}, "confusion": {}}
    for m in methods:
        agg = Metrics(m)
        for r in rs:
            if r.method == m:
                agg.add(r)
        tables["overall"].append(agg.row())
        tables["reliability"][m] = reliability(agg.calibration)
        tables.setdefault("reliability_within_group", {})[m] = reliability(agg.within_group)
        tables.setdefault("reliability_across_groups", {})[m] = reliability(agg.across_groups)
        tables["confusion"][m] = {f"{a} -> {b}": n for (a, b), n in sorted(agg.confusion.items())}
    tables["targets"] = []
    for m in methods:
        for sev in ("total", "loss50", "loss30"):
            agg = Metrics(m)
            for r in rs:
                if r.method == m and r.condition.get("severity") == sev:
                    keep = [i for i, f in enumerate(r.failures) if f.load is not None and f.load >= 0.15]
                    if keep:
                        agg.add(replace_failures(r, keep))
            if agg.n_failures:
                row = agg.row()
                tables["targets"].append({"method": m, "severity": sev, "failures": agg.n_failures,
                                          **{k: row[k] for k in ("detection_rate", "delay_median_s", "delay_p95_s",
                                                                 "group_accuracy", "named_right",
                                                                 "effectiveness_mae")}})
    tables["health"] = health_table(rs, methods)
    if any(r.condition.get("kind") == "trip" for r in rs):
        tables["trips"] = trip_table(rs, methods)
    for key in ("severity", "load", "lost force", "wind", "sea", "vessel", "kind", "thruster"):
        rows = []
        values = sorted({str(r.condition.get(key)) for r in rs if key in r.condition})
        for val in values:
            for m in methods:
                agg = Metrics(m)
                for r in rs:
                    if r.method == m and str(r.condition.get(key)) == val:
                        agg.add(r)
                if agg.n_failures or agg.fault_free_hours:
                    rows.append({key: val, **agg.row()})
        tables["by_condition"][key] = rows
    return tables


HEALTH_LOAD = 0.15  # thrusters carrying at least this share of their rating are scored


def trip_table(rs: list[CaseResult], methods: list[str]) -> list[dict]:
    """Thrusters back within four minutes (kind `trip`), per method and time down, those at HEALTH_LOAD or more
    apart: the share reported as an episode, listed only as a shorter alarm (`transients`), either, and the group
    right among those; with every method's shorter alarms that no failure explains, per hour of log."""
    rows = []
    for m in methods:
        mine = [r for r in rs if r.method == m and r.condition.get("kind") == "trip"]
        spare = sum(r.transient_alarms for r in rs if r.method == m)
        hours = sum(r.hours for r in rs if r.method == m)
        for length in ["all", *sorted({r.condition["trip"] for r in mine}, key=lambda b: int(b.split("-")[0]))]:
            for loaded in (False, True):
                found = [(f, e, t) for r in mine if length in ("all", r.condition["trip"])
                         for f, e, t in zip(r.failures, r.matched, r.transients or (None,) * len(r.failures),
                                            strict=True)
                         if not loaded or (f.load is not None and f.load >= HEALTH_LOAD)]
                if not found:
                    continue
                either = [(f, e or t) for f, e, t in found if e or t]
                as_episode = float(np.mean([e is not None for _, e, _ in found]))
                rows.append({"method": m, "down": length, "load": "15 % or more" if loaded else "any",
                             "trips": len(found), "episode": round(as_episode, 3),
                             "shorter_alarm_only": round(float(np.mean([e is None and t is not None
                                                                        for _, e, t in found])), 3),
                             "either": round(len(either) / len(found), 3),
                             "group_right": (round(float(np.mean([x["group"] == f.group for f, x in either])), 3)
                                             if either else None),
                             "unexplained_shorter_alarms_per_hour": round(spare / hours, 4) if hours else None})
    return rows


def health_table(rs: list[CaseResult], methods: list[str]) -> list[dict]:
    """Thruster health against the truth, for thrusters carrying HEALTH_LOAD or more: the failed thruster of logs
    whose failure starts in the log, the failed thruster of logs degraded from the start, every other thruster.
    The first and last are split by whether the thruster shares its group with another (a close pair, whose loss
    the isolation splits between both) or is alone in it. A failed thruster of a close pair is also scored as its
    pair's mean against the pair's true mean: what the motion can tell, as the commands of a pair are alike."""
    rows = []
    for m in methods:
        groups: dict[str, list[float]] = {}
        for r in rs:
            if r.method != m or not r.health:
                continue
            failed = {f.thruster: f.from_start for f in r.failures}
            group_of = _group_of(r.condition["vessel"])
            for nm, h in r.health.items():
                if h["load"] is None or h["load"] < HEALTH_LOAD:
                    continue
                pair = [x for x in r.health if group_of[x] == group_of[nm]]
                shares = " (shares its group)" if len(pair) > 1 else " (alone in its group)"
                key = ("healthy" + shares if nm not in failed else "degraded from the start" if failed[nm] else
                       "failed in the log" + shares)
                groups.setdefault(key, []).append(abs(h["estimate"] - h["truth"]))
                if nm in failed and not failed[nm] and len(pair) > 1:
                    mean = np.mean([[r.health[x]["estimate"], r.health[x]["truth"]] for x in pair], axis=0)
                    groups.setdefault(PAIR_MEAN, []).append(abs(float(mean[0] - mean[1])))
        for key in sorted(groups, key=_HEALTH_ORDER.index):
            e = np.asarray(groups[key])
            rows.append({"method": m, "thrusters": key, "n": len(e), "mae": float(e.mean()),
                         "within_0.1": float(np.mean(e <= 0.1))})
    return rows


PAIR_MEAN = "failed in the log (shares its group): the pair's mean"
_HEALTH_ORDER = ("failed in the log (alone in its group)", "failed in the log (shares its group)", PAIR_MEAN,
                 "degraded from the start", "healthy (alone in its group)", "healthy (shares its group)")


@functools.cache
def _group_of(vessel: str) -> dict[str, str]:
    """Each thruster's group on a vessel of the benchmark."""
    v, _ = vessel_of(vessel)
    return dict(zip(v.names, v.groups, strict=True))


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.3g}" if abs(v) < 100 else f"{v:.0f}"
    return str(v)


def md_table(rows: list[dict], cols) -> list[str]:
    """A markdown table of `rows` in the columns `cols`, values through _fmt."""
    return ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols),
            *["| " + " | ".join(_fmt(r.get(c)) for c in cols) + " |" for r in rows]]


def markdown(tables: dict, subset: str, cases: int, seconds: float, command: str) -> str:
    cols = ["method", "failures", "detection_rate", "false_alarms_per_hour", "fault_free_hours", "repeats_per_failure",
            "delay_median_s",
            "delay_p95_s", "before_dp_warning", "thruster_accuracy", "named_right", "group_accuracy",
            "effectiveness_mae", "brier", "wrong_at_p08", "onset_error_median_s", "onset_in_interval", "errors"]
    lines = [f"# FDI benchmark, subset `{subset}`", "", f"Command: `{command}`  ",
             f"Date: {time.strftime('%Y-%m-%d')}; {cases} logs; {seconds:.0f} s on this machine.", "",
             "## Overall", "", *md_table(tables["overall"], cols)]
    for key, rows in tables["by_condition"].items():
        if not rows:
            continue
        lines += ["", f"## By {key}", "", *md_table(rows, [key, *cols])]
    if tables.get("targets"):
        tc = ["method", "severity", "failures", "detection_rate", "delay_median_s", "delay_p95_s", "group_accuracy",
              "named_right", "effectiveness_mae"]
        lines += ["", "## Failures of thrusters carrying 15 % of their rating or more", "",
                  *md_table(tables["targets"], tc)]
    if tables.get("health"):
        lines += ["", "## Thruster health over the log (thrusters carrying 15 % of their rating or more)", "",
                  *md_table(tables["health"], ["method", "thrusters", "n", "mae", "within_0.1"])]
    if tables.get("trips"):
        lines += ["", "## Thrusters back within four minutes (kind `trip`)", "",
                  *md_table(tables["trips"], list(tables["trips"][0]))]
    for key, title in (("reliability", "every thruster of every detected episode"),
                       ("reliability_within_group", "within the true group: p_i / p_group of its members"),
                       ("reliability_across_groups", "each group's probability")):
        lines += ["", f"## Calibration of the stated probabilities ({title})", ""]
        for m, rows in tables.get(key, {}).items():
            if rows:
                lines.append(f"- {m}: " + "; ".join(f"{r['bin']}: stated {r['stated']:.2f}, observed "
                                                     f"{r['observed']:.2f} (n={r['n']})" for r in rows))
    lines += ["", "## What each failure was reported as", ""]
    for m, conf in tables["confusion"].items():
        if conf:
            lines.append(f"- {m}: " + ", ".join(f"{k}: {v}" for k, v in conf.items()))
    return "\n".join(lines) + "\n"


def rescore(path: Path, report_dir: Path) -> int:
    """Tables of a results file computed again from its stored cases (the analyses are not rerun)."""
    doc = json.loads(path.read_text())
    doc["tables"] = aggregate(doc["cases"])
    doc["meta"]["rescored"] = time.strftime("%Y-%m-%d")
    path.write_text(json.dumps(doc, indent=1))
    subset = path.stem.removeprefix("fdi-").split("-")[0]
    meta = doc["meta"]
    (report_dir / f"{path.stem}.md").write_text(markdown(doc["tables"], subset, meta["cases"], meta["seconds"],
                                                         meta["command"]))
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--subset", default="ci", choices=SUBSETS)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--data", type=Path, default=DATA_DIR)
    ap.add_argument("--results", type=Path, default=ROOT / "benchmarks" / "results")
    ap.add_argument("--report", type=Path, default=ROOT / "docs" / "benchmarks")
    ap.add_argument("--sweep", action="store_true", help="also run the threshold sweep variants of both methods")
    ap.add_argument("--ablation", action="store_true",
                    help="also run without a wind model and with the simulator's true wind curves")
    ap.add_argument("--only", nargs="+", metavar="METHOD",
                    help="run just these methods (names as in the tables, from any of the sets above)")
    ap.add_argument("--every", type=int, default=1, metavar="K",
                    help="only every K-th case of the subset (quick looks while tuning; reports use all)")
    ap.add_argument("--tag", help="name of the results: benchmarks/results/fdi-<subset>-<tag>.json (default from the "
                                  "options)")
    ap.add_argument("--grep", metavar="REGEX", help="only the cases whose name matches (quick looks while tuning)")
    ap.add_argument("--rescore", type=Path, metavar="RESULTS_JSON",
                    help="score the cases stored in a results file again with today's scoring (new columns) and "
                         "rewrite its tables and report; nothing is simulated or analysed")
    args = ap.parse_args(argv)
    if args.rescore is not None:
        return rescore(args.rescore, args.report)
    cases = [c for c in matrix(args.subset) if args.grep is None or re.search(args.grep, c.name)][:: args.every]
    methods = dict(METHODS) | (SWEEP if args.sweep else {}) | (ABLATION if args.ablation else {})
    if args.only:
        known = dict(METHODS) | SWEEP | ABLATION | CANDIDATES
        unknown = [m for m in args.only if m not in known]
        if unknown:
            ap.error(f"unknown method(s) {unknown}; known: {sorted(known)}")
        methods = {m: known[m] for m in args.only}
    args.data.mkdir(parents=True, exist_ok=True)
    made_with = provenance(methods)  # the code as it is when the run starts
    t0 = time.time()
    results: list[dict] = []
    # spawn, not fork: polars' thread pool does not survive a fork (workers deadlock)
    with ProcessPoolExecutor(max_workers=args.jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {pool.submit(run_case, c, args.data, methods): c for c in cases}
        for i, fut in enumerate(as_completed(futures), 1):
            results += fut.result()
            print(f"\r[{i}/{len(cases)}] {futures[fut].name:<60}", end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)
    seconds = time.time() - t0
    tables = aggregate(results)
    args.results.mkdir(parents=True, exist_ok=True)
    tag = (args.subset + (f"-every{args.every}" if args.every > 1 else "") + ("-grep" if args.grep else "")
           + ("-sweep" if args.sweep else "")
           + ("-ablation" if args.ablation else "") + ("-only" if args.only else ""))
    if args.tag:
        tag = f"{args.subset}-{args.tag}"
    command = (f"python -m benchmarks.fdi.run --subset {args.subset}"
               + (f" --every {args.every}" if args.every > 1 else "")
               + (f" --grep '{args.grep}'" if args.grep else "")
               + (" --sweep" if args.sweep else "")
               + (" --ablation" if args.ablation else "")
               + (" --only " + " ".join(f"'{m}'" for m in args.only) if args.only else "")
               + (f" --tag {args.tag}" if args.tag else ""))
    meta = {"date": time.strftime("%Y-%m-%d"), "cases": len(cases), "seconds": round(seconds), "command": command,
            "load": LOAD_DEFINITION,
            **made_with}
    (args.results / f"fdi-{tag}.json").write_text(json.dumps({"meta": meta, "tables": tables, "cases": results},
                                                             indent=1))
    args.report.mkdir(parents=True, exist_ok=True)
    md = markdown(tables, args.subset, len(cases), seconds, command)
    (args.report / f"fdi-{tag}.md").write_text(md)
    print(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
