"""The outside simulator's sample logs (sample_logs/outside/, made by benchmarks/outside/samples.py on MCSimPython's
hulls): heavy seas raise no episode; a loss that takes the vessel off station is an episode, named."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
from mcap.reader import make_reader

from dpfdi_batch.fdi.analysis import analyze_voyage
from dpfdi_batch.fdi.excursion import excursion_samples
from dpfdi_batch.fdi.methods import METHODS
from dpfdi_batch.runner import load_voyage

OUTSIDE = Path(__file__).resolve().parents[1] / "sample_logs" / "outside"


def _scenario(path: Path) -> dict:
    with open(path, "rb") as f:
        for m in make_reader(f).iter_metadata():
            if m.name == "dpfdi.scenario":
                return json.loads(m.metadata["scenario_json"])
    raise AssertionError(f"{path}: no dpfdi.scenario metadata")


def _voyage(stem: str):
    path = OUTSIDE / f"{stem}.mcap"
    return load_voyage(path)[0], _scenario(path)  # the vessel file the log carries


def test_heavy_seas_of_the_outside_simulator_raise_no_episode():
    voyage, truth = _voyage("csad_hs4_fault_free")
    assert truth["hs_m"] >= 4.0 and not truth["failures"]  # the premise: rough water, nothing failed
    analysis = analyze_voyage(voyage, METHODS["default"])
    assert analysis.episodes == () and analysis.transients == ()


def test_a_loss_that_takes_the_vessel_off_station_is_an_episode_naming_the_thruster():
    voyage, truth = _voyage("gunnerus_azi_port_total")
    onset = truth["failures"][0]["onset_s"]
    off = excursion_samples(voyage)
    assert not off[voyage.t_s < onset].any() and off[voyage.t_s >= onset].any()  # 3 m / 3 deg only after it
    analysis = analyze_voyage(voyage, METHODS["default"])
    assert len(analysis.episodes) == 1
    ep = analysis.episodes[0]
    assert onset < ep.detected_at_s < onset + 60.0 and ep.ended_at_s is None
    assert ep.thruster == "azi_port" and ep.effectiveness is not None and ep.effectiveness < 0.2
    assert analysis.transients == ()


def test_excursions_are_measured_from_the_setpoint_or_the_station_held():
    """With the log's setpoint and without it (the median pose of the ten minutes before), the vessel is seen to
    leave its station at the same time on a log whose setpoint never moves."""
    voyage, _ = _voyage("gunnerus_azi_port_total")
    with_setpoint = excursion_samples(voyage)
    frame = voyage.frame.drop([c for c in voyage.frame.columns if c.startswith("setpoint_")])
    without = excursion_samples(replace(voyage, frame=frame))
    assert voyage.setpoint is not None and with_setpoint.any() and without.any()
    t = voyage.t_s
    assert abs(t[np.argmax(with_setpoint)] - t[np.argmax(without)]) <= 10.0


def test_with_the_wave_drift_learnt_from_the_log_heavy_seas_stay_quiet_and_the_loss_is_still_named():
    """The wave drift option (model/wavedrift.py) on both samples: no episode in Hs 4.7 m, and the port azimuth's
    loss found within a minute and named as without it."""
    method = replace(METHODS["default"], wave_drift=True, name="default, wave drift learnt")
    voyage, _ = _voyage("csad_hs4_fault_free")
    quiet = analyze_voyage(voyage, method)
    assert quiet.episodes == () and quiet.transients == ()
    voyage, truth = _voyage("gunnerus_azi_port_total")
    onset = truth["failures"][0]["onset_s"]
    found = analyze_voyage(voyage, method)
    assert [e.thruster for e in found.episodes] == ["azi_port"]
    assert onset < found.episodes[0].detected_at_s < onset + 60.0
