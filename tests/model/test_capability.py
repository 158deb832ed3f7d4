"""The attainable set of the thrusters and the reserve it gives: against loads worked out by hand on the paper's
OSV-83, and against scipy's HiGHS solving the capability linear programme itself, thruster force by thruster force."""

from dataclasses import replace

import numpy as np
import pytest
from scipy.optimize import linprog

from dpfdi_batch.errors import VesselFileError
from dpfdi_batch.model.capability import (
    AZIMUTH_SIDES,
    RESERVE_CAP,
    CapabilityError,
    capability,
    single_failures,
    worst_single_failure,
)
from dpfdi_batch.model.vessel import load_vessel, parse_vessel
from dpfdi_batch.resources import default_vessel_path
from dpfdi_batch.tomlfile import read_toml

from ..conftest import ROOT

MAINS = 2 * 4.0e5  # OSV-83: two mains of 400 kN push along the centre line; four 120 kN tunnels push sideways
TUNNELS = 4 * 1.2e5


@pytest.fixture(scope="module")
def osv():
    return load_vessel(default_vessel_path())


def test_reserve_of_loads_worked_out_by_hand(osv):
    cap = capability(osv)
    loads = np.array([[MAINS, 0, 0], [-MAINS / 2, 0, 0], [0, TUNNELS / 4, 0], [0, 0, 0], [np.nan, 0, 0]])
    r = cap.reserve(loads)
    assert r[:3] == pytest.approx([1.0, 2.0, 4.0], rel=1e-6)  # the mains just hold it; twice; four times
    assert r[3] == RESERVE_CAP and np.isnan(r[4])  # no load: "10 or more"; no estimate: none


def test_the_worst_single_failure_of_a_surge_load_is_a_main(osv):
    worst, which = worst_single_failure(np.array([[MAINS / 2, 0, 0]]), single_failures(osv))
    assert worst[0] == pytest.approx(1.0, rel=1e-6)  # one main left holds half the mains' load exactly
    assert osv.names[which[0]] in ("main_port", "main_stbd")


def _lp_reserve(vessel, load, sides=AZIMUTH_SIDES):
    """max lambda s.t. the thruster forces sum to -lambda load, each within its limits: fixed thrusters by their
    thrust, azimuths by (Fx, Fy) inside the polygon of `sides` inscribed in their disc. In units of 100 kN and
    100 kN x 50 m, so that HiGHS meets its tolerances on every axis alike."""
    unit, arm = 1e5, 50.0
    scale = np.array([1.0, 1.0, 1.0 / arm])
    cols, bounds, a_ub, b_ub = [], [], [], []
    for t in vessel.thrusters:
        if t.kind == "azimuth":
            j = len(cols)
            cols += [np.array([1.0, 0.0, -t.y_m]) * scale, np.array([0.0, 1.0, t.x_m]) * scale]
            bounds += [(None, None), (None, None)]
            for k in range(sides):  # the polygon's edges: its vertices at angles 2 pi k / sides
                mid = np.pi * (2 * k + 1) / sides
                a_ub.append((j, np.cos(mid), np.sin(mid)))
                b_ub.append(t.max_thrust_n / unit * np.cos(np.pi / sides))
        else:
            cols.append(np.asarray(t.column) * scale)
            bounds.append((-t.astern_n / unit, t.max_thrust_n / unit))
    nvar = len(cols) + 1
    rows = np.zeros((len(a_ub), nvar))
    for i, (j, c, s_) in enumerate(a_ub):
        rows[i, j], rows[i, j + 1] = c, s_
    a_eq = np.column_stack([np.array(cols).T, np.asarray(load) * scale / unit])  # T f + lambda load = 0
    res = linprog(np.r_[np.zeros(nvar - 1), -1.0], A_ub=rows if a_ub else None, b_ub=b_ub if b_ub else None,
                  A_eq=a_eq, b_eq=np.zeros(3), bounds=[*bounds, (0, None)], method="highs",
                  options={"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10})
    assert res.status == 0, res.message
    return res.x[-1]


@pytest.mark.parametrize("vessel_file", ["osv83", "psv5"])
def test_the_polytope_gives_what_the_linear_programme_gives(vessel_file):
    vessel = load_vessel(ROOT / "pipelines" / "vessels" / f"{vessel_file}.toml")
    rng = np.random.default_rng(7)
    loads = rng.normal(size=(40, 3)) * np.array([2e5, 2e5, 5e6])
    cap = capability(vessel)
    got = cap.reserve(loads)
    want = np.array([min(_lp_reserve(vessel, load), RESERVE_CAP) for load in loads])
    assert got == pytest.approx(want, rel=1e-6, abs=1e-9)


def _vessel_text(edit) -> dict:
    doc, _ = read_toml(default_vessel_path(), VesselFileError, "vessel file")
    edit(doc)
    return doc


def test_a_thruster_that_pushes_one_way_only_gives_no_reserve_against_a_load_it_cannot_meet(osv):
    def one_way(doc):
        for t in doc["thrusters"]:
            if t["kind"] == "main":
                t["max_astern_thrust_n"] = 0.0
    vessel = parse_vessel(_vessel_text(one_way), "one_way.toml")
    cap = capability(vessel)
    # a load pushing the hull forward needs the mains astern: none, so 0 (not a wrong number); aft is as before
    assert cap.reserve(np.array([[1e5, 0, 0], [-1e5, 0, 0]])) == pytest.approx([0.0, 8.0], abs=1e-9)


def test_thrusters_left_that_cannot_push_every_way_are_said_so(osv):
    only_mains = np.array([0.0 if t.kind == "tunnel" else 1.0 for t in osv.thrusters])
    with pytest.raises(CapabilityError, match="cannot produce force in all of surge, sway and yaw"):
        capability(osv, only_mains, "tunnels lost")


def test_the_largest_wind_scale_is_where_the_reserve_is_one(osv):
    cap = capability(replace(osv))
    base = np.array([-5e4, 2e4, 1e5])
    unit = np.array([[-300.0, 100.0, 2e3], [0.0, -500.0, -8e3]])
    s = cap.largest_scale(base, unit)
    assert cap.reserve(base + s[:, None] * unit) == pytest.approx([1.0, 1.0], rel=1e-6)
