"""What else could explain an episode: thrusters of different groups that pushed alike are said to, even where
the isolation named one of them."""

from dataclasses import replace
from types import SimpleNamespace

import numpy as np

from benchmarks.fdi.matrix import matrix_case
from benchmarks.fdi.run import load_case
from dpfdi_batch.fdi.analysis import analyze_voyage
from dpfdi_batch.fdi.explain import ALIKE, _alike, caveats
from dpfdi_batch.fdi.methods import METHODS
from dpfdi_batch.simulator import resolve_vessel


def test_a_forward_azimuth_turned_athwartships_pushes_like_the_bow_tunnel_and_unlike_the_stern_one():
    vessel, _ = resolve_vessel("psv5")  # bow tunnel 26 m forward, azi_fwd 18 m forward, stern tunnel 25 m aft
    names = list(vessel.names)
    bow, azi, stern = names.index("bow"), names.index("azi_fwd"), names.index("stern")
    angles = np.full((100, len(names)), np.nan)
    during = np.ones(100, dtype=bool)
    angles[:, azi] = np.deg2rad(90.0)
    athwart = SimpleNamespace(vessel=vessel, thrust_columns=vessel.columns_at(angles))
    assert _alike(athwart, during, bow, azi) >= ALIKE
    assert _alike(athwart, during, bow, stern) < 0.8  # the same direction, the opposite moment
    angles[:, azi] = np.deg2rad(45.0)  # the vessel file's angle: half its force goes ahead
    assert _alike(SimpleNamespace(vessel=vessel, thrust_columns=vessel.columns_at(angles)), during, bow, azi) < ALIKE


def test_a_named_thruster_with_a_look_alike_in_another_group_says_the_group_is_uncertain(tmp_path):
    """The PSV-5's forward azimuth, saturated athwartships in current, fails; the bow tunnel beside it, saturated
    too, pushes alike. Whichever of the two the isolation leans to, the caveats say that the evidence does not
    settle it, so that a named thruster at p = 0.6 is not read as a settled group. Detected by the windows alone
    (13 s later than with the sequential test), the isolation names bow at 0.62; the default's, from 1112.5 s, is
    0.53 / 0.47 and names neither, and its caveat says the two cannot be told apart."""
    case = matrix_case("report", "psv5-any-azi_fwd-total-w12-current-s4")
    voyage = load_case(case, tmp_path)[2]  # simulated into tmp_path
    analysis = analyze_voyage(voyage, replace(METHODS["default"], glr_ratio=0.0))
    ep = analysis.episodes[0]
    p = dict(zip(analysis.voyage.vessel.names, ep.isolation.probabilities, strict=True))
    assert ep.detected_at_s > 1107.0 and p["bow"] + p["azi_fwd"] > 0.95 and min(p["bow"], p["azi_fwd"]) > 0.2
    said = [c for c in caveats(analysis, 0) if "pushed alike" in c]
    assert len(said) == 1 and "bow" in said[0] and "azi_fwd" in said[0] and "in different groups" in said[0]
    assert ep.thruster in ("bow", "azi_fwd")  # named (bow at 0.62 on 2026-12-15), yet not settled:
    assert f"leans to {ep.thruster} without settling it" in said[0]
    default = analyze_voyage(voyage, METHODS["default"])
    # neither is named, nor a group (the two are in different groups, so the likelier group is no likelier)
    assert default.episodes[0].thruster is None and default.episodes[0].group is None
    said = [c for c in caveats(default, 0) if "pushed alike" in c]
    assert len(said) == 1 and "cannot tell them apart" in said[0] and "neither a thruster nor a group" in said[0]
