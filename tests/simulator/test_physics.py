"""The simulator's physics is its own (issue 35: the benchmark's truth is not the detector's model), and the two
agree: the simulated vessel's wind curves, thrust columns and wind load scale against `dpfdi_batch.model`'s, each
written apart from the other, so that a mistake in either shows here."""

import ast
from pathlib import Path

import numpy as np
import pytest

from dpfdi_batch.model.windcoef import Blendermann
from dpfdi_batch.simulator import resolve_vessel
from dpfdi_batch.simulator.physics import TABLE_ROW, TrueWind, vessel_thrust_columns, wind_load_scale, wrap_angle

SIMULATOR = Path(__file__).resolve().parents[2] / "dpfdi_batch" / "simulator"
ROWS = [TABLE_ROW, {"cdt": 0.78, "cdl_af_bow": 0.45, "cdl_af_stern": 0.70, "delta": 0.65, "sl_over_loa": 0.08}]


def test_the_simulator_takes_nothing_of_the_model_package_but_the_vessel_file_reader():
    taken = set()
    for path in SIMULATOR.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and "model" in node.module.split("."):
                taken |= {(node.module, a.name) for a in node.names}
    assert taken <= {("model.vessel", "Vessel"), ("model.vessel", "load_vessel")}, taken


@pytest.mark.parametrize("row", ROWS)
def test_its_wind_curves_are_blendermanns_as_the_model_has_them(row):
    g = np.linspace(-3 * np.pi, 3 * np.pi, 20001)
    ours = TrueWind(**row, frontal_area_m2=300.0, lateral_area_m2=900.0)(g)
    model = Blendermann(**row, frontal_area_m2=300.0, lateral_area_m2=900.0)(g)
    assert np.allclose(ours, model, rtol=0, atol=1e-12)
    side = np.deg2rad([30.0, 120.0])  # the table's signs: C_X changes sign at the beam, C_Y keeps it on one side
    c = TrueWind(**row, frontal_area_m2=300.0, lateral_area_m2=900.0)(side)
    assert c[0, 0] < 0 < c[1, 0] and (c[:, 1] > 0).all()


@pytest.mark.parametrize("name", ["osv83", "psv5"])
def test_its_thrust_columns_and_wind_scale_are_the_models(name):
    vessel, _ = resolve_vessel(name)
    assert np.allclose(vessel_thrust_columns(vessel), vessel.T, rtol=0, atol=1e-9)
    assert np.allclose(wind_load_scale(vessel), vessel.wind_scale, rtol=1e-15)
    assert np.allclose(wind_load_scale(vessel, 1.1), 1.1 * vessel.wind_scale, rtol=1e-12)


def test_angles_wrap_to_a_half_open_turn():
    w = wrap_angle(np.array([np.pi, -np.pi, 3 * np.pi, 0.5, -7.0]))
    assert np.allclose(w, [np.pi, np.pi, np.pi, 0.5, -7.0 + 2 * np.pi])
