"""The project simulator's slow wave drift in a sea state (Newman's approximation): its size grows with the sea and
the hull, and a realistic one raises no episode."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from dpfdi_batch.fdi.analysis import analyze_voyage
from dpfdi_batch.fdi.methods import METHODS
from dpfdi_batch.runner import load_voyage
from dpfdi_batch.simulator.environment import drift_coefficients, jonswap, wave_drift

from ..conftest import make_log

T = np.arange(0.0, 7200.0, 0.5)
OSV = (82.7, 23.058)  # OSV-83's length between perpendiculars and beam, m


def _drift(hs, rel=0.0, hull=OSV, seed=1):
    return wave_drift(np.random.default_rng(seed), T, hs, 4.8 * np.sqrt(hs) + 1.0, rel, *hull)


def test_the_spectrum_holds_its_significant_wave_height():
    w = np.linspace(0.2, 3.0, 4000)
    s = jonswap(w, 3.0, 9.0)
    assert abs(4.0 * np.sqrt(np.sum(0.5 * (s[1:] + s[:-1]) * np.diff(w))) - 3.0) < 1e-9
    assert abs(w[np.argmax(s)] - 2 * np.pi / 9.0) < 0.01


def test_drift_grows_with_the_square_of_the_wave_height_and_pushes_down_wave():
    """Same sea drawn at twice the height: four times the force, sample by sample (the same wave groups); head
    seas push the hull aft, seas from starboard to port."""
    one, two = _drift(2.0), wave_drift(np.random.default_rng(1), T, 4.0, 4.8 * np.sqrt(2.0) + 1.0, 0.0, *OSV)
    assert np.allclose(two, 4.0 * one)
    assert one[:, 0].mean() < 0 and abs(one[:, 1]).max() < 1e-6 * abs(one[:, 0]).max()
    beam = _drift(2.0, np.pi / 2)
    assert beam[:, 1].mean() < 0 and abs(beam[:, 0].mean()) < 1e-6 * abs(beam[:, 1].mean())


def test_its_mean_is_newmans_mean_drift_and_it_wanders_with_the_wave_groups():
    """Over a long record the force's mean is sum_i a_i^2 D_i (the diagonal of the QTF) and its standard deviation
    is of the same size (a wave group's drift is an envelope squared); a drillship-sized hull feels far more."""
    hs, tp = 3.0, 4.8 * np.sqrt(3.0) + 1.0
    rng = np.random.default_rng(5)
    f = wave_drift(rng, np.arange(0.0, 40 * 3600.0, 1.0), hs, tp, 0.0, *OSV)
    w = np.linspace(0.25, 2.0, 80)
    mean = np.sum(2.0 * jonswap(w, hs, tp) * np.gradient(w) * drift_coefficients(w, *OSV, 0.0)[:, 0])
    assert abs(f[:, 0].mean() / mean - 1.0) < 0.15
    assert 0.6 < f[:, 0].std() / abs(f[:, 0].mean()) < 1.6
    assert abs(f[:, 0].mean()) > 5 * 4.0e3  # several times the fixed drift the simulator had whatever the sea
    assert abs(_drift(3.0, hull=(232.0, 40.0))[:, 0].mean()) > 3 * abs(_drift(3.0)[:, 0].mean())


ROUGH_SEAS = replace(METHODS["default"], bias_memories=(300.0, 600.0, 900.0, 1800.0), confirm_final=True)


def test_a_realistic_wave_drift_in_the_project_simulator_raises_no_episode_with_the_drift_options(tmp_path):
    """OSV-83 in Hs 3 m from 20 deg off the bow with 12 m/s wind for an hour, nothing failing: its surge drift has a
    standard deviation of tens of kN, several times the simulator's old fixed one. With the bias memory learnt on the
    voyage and an episode confirmed on its final span (`bias_memories`, `confirm_final`) no episode is raised; the
    default, which has neither, raises two here (a known limit: README, "Rough seas")."""
    assert _drift(3.0, np.deg2rad(20.0))[:, 0].std() > 5 * 4.0e3
    log = make_log(tmp_path / "seas.mcap", scenario={"duration_s": 3600.0, "seed": 1, "warmup_s": 300.0},
                   wind={"speed_mps": 12.0, "from_deg": 20.0},
                   waves={"hs_m": 3.0, "from_deg": 20.0, "amplitude_m": 0.15, "period_s": 9.3})
    voyage = load_voyage(log)[0]
    assert analyze_voyage(voyage, ROUGH_SEAS).episodes == ()
    assert len(analyze_voyage(voyage, METHODS["default"]).episodes) > 0  # the limit it shows, for as long as it stands
