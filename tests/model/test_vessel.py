import numpy as np
import pytest

from dpfdi_batch.errors import VesselFileError
from dpfdi_batch.model.vessel import thrust_force, thrust_forces_each, vessel_from_text
from dpfdi_batch.model.windows import ThrusterForces
from dpfdi_batch.resources import data_dir

FIVE = (data_dir("pipelines") / "vessels" / "psv5.toml").read_text()


def test_default_vessel_is_the_papers(vessel):
    assert vessel.name == "OSV-83"
    assert vessel.mass_kg == pytest.approx(1.0179e7)
    assert vessel.names == ("bow1", "bow2", "stern1", "stern2", "main_port", "main_stbd")
    # Fossen supply vessel in Bis scaling: M11 = 1.1274 m
    assert vessel.M[0, 0] == pytest.approx(1.1274 * 1.0179e7, rel=1e-4)
    T = vessel.T
    assert T.shape == (3, 6)
    np.testing.assert_allclose(T[:, 0], [0.0, 1.0, 35.0], atol=1e-12)  # bow tunnel: sway with yaw arm x
    np.testing.assert_allclose(T[:, 4], [1.0, 0.0, 5.0], atol=1e-12)  # port main: surge, arm -y
    bow = [t.x_m for t in vessel.thrusters[:2]]
    assert abs(bow[0] - bow[1]) == pytest.approx(vessel.length_pp_m / 40, rel=0.25)


def test_five_thruster_vessel_with_an_azimuth():
    v = vessel_from_text(FIVE, "five.toml")
    assert v.T.shape == (3, 5)
    np.testing.assert_allclose(v.T[:, 1], [np.sqrt(0.5), np.sqrt(0.5), 18 * np.sqrt(0.5)], atol=1e-9)
    assert v.groups == ("bow", "azi_fwd", "stern", "main_port", "main_stbd")


@pytest.mark.parametrize("edit, words", [
    (("mass_kg = 4.0e6", "mass_kg = -4.0e6"), "vessel.mass_kg must be positive"),
    (("max_thrust_n = 8.0e4", "max_thrust_n = 0.0"), "thrusters[0].max_thrust_n must be positive"),
    (("max_thrust_n = 8.0e4\n", ""), "missing key thrusters[0].max_thrust_n"),  # no rating: no reserve to guess
    (("1.84032e+09]]", "-1.84032e+09]]"), "positive definite"),
    (('name = "PSV-5"\n', ""), "missing key vessel.name"),
    (('kind = "tunnel"', 'kind = "jet"'), "thrusters[0].kind"),
    (("x_m = 26.0", 'x_m = "bow"'), "thrusters[0].x_m must be a number"),
    (("M = [[4.5096e+06, 0, 0], [0, 7.5608e+06, -1.7856e+07], [0, -1.7856e+07, 1.84032e+09]]",
      "M = [[1, 2], [3, 4]]"), "3x3"),
])
def test_bad_vessel_files_name_file_and_key(edit, words):
    with pytest.raises(VesselFileError) as e:
        vessel_from_text(FIVE.replace(*edit, 1), "five.toml")
    assert "five.toml" in str(e.value) and words in str(e.value)


def test_unknown_keys_in_a_vessel_file_are_named_not_passed_silently():
    v = vessel_from_text(FIVE.replace("x_m = 26.0", "x_m = 26.0\nx_pos = 26.0", 1) + "\n[hull]\nimo = 1\n", "five.toml")
    assert any("thrusters[0].x_pos" in w for w in v.warnings) and any("[hull]" in w for w in v.warnings)
    assert all("five.toml" in w for w in v.warnings)


def test_thrusters_that_cannot_yaw_are_rejected():
    text = FIVE
    for x in ("26.0", "18.0", "-25.0"):
        text = text.replace(f"x_m = {x}", "x_m = 0.0")
    text = text.replace("angle_deg = 45.0", "angle_deg = 90.0").replace("y_m = -4.0", "y_m = 0.0").replace(
        "y_m = 4.0", "y_m = 0.0")
    with pytest.raises(VesselFileError, match="cannot produce force"):
        vessel_from_text(text, "flat.toml")


def test_every_shipped_vessel_loads():
    from dpfdi_batch.model.vessel import load_vessel

    files = list((data_dir("pipelines") / "vessels").iterdir())
    assert files
    for f in files:
        assert load_vessel(f).T.shape[0] == 3


def test_each_thrusters_force_alone_is_its_share_of_the_total(vessel):
    """thrust_forces_each: thruster j's force is thrust_force with only j commanded, fixed or logged angles, and the
    forces add up to the total."""
    rng = np.random.default_rng(3)
    thrust = rng.normal(size=(200, 6)) * 2e4
    columns = vessel.columns_at(rng.uniform(-np.pi, np.pi, size=(200, 6)))
    for cols in (None, columns):
        each = thrust_forces_each(thrust, vessel.T, cols)
        assert each.shape == (6, 200, 3)
        for j in range(6):
            np.testing.assert_array_equal(each[j], thrust_force(thrust, vessel.T, cols, np.eye(6)[j]))
        np.testing.assert_allclose(each.sum(axis=0), thrust_force(thrust, vessel.T, cols), rtol=1e-12, atol=1e-6)
        lazy = ThrusterForces(thrust, vessel.T, cols)  # the sequential test's: one thruster made when asked
        assert len(lazy) == 6 and all(np.array_equal(lazy[j], each[j]) for j in range(6))
        with pytest.raises(IndexError):
            lazy[6]


OSV83 = (data_dir("pipelines") / "vessels" / "osv83.toml").read_text()


@pytest.mark.parametrize("edit, words", [
    (('group = "bow"', 'gruop = "bow"'), "unknown key thrusters[0].gruop: did you mean thrusters[0].group?"),
    (("beam_m", "beem_m"), "unknown key vessel.beem_m: did you mean vessel.beam_m?"),
    (("[wind]", "[wnid]"), "unknown table wnid: did you mean wind?"),
])
def test_a_misspelt_key_is_an_error_naming_the_key_meant(edit, words):
    """A misspelt group would pool the thruster with no other and change the verdict; a misspelt beam would be
    reported missing without the key the file has."""
    with pytest.raises(VesselFileError) as e:
        vessel_from_text(OSV83.replace(*edit, 1), "osv.toml")
    assert words in str(e.value) and "osv.toml" in str(e.value)


def test_an_astern_rating_is_read_and_defaults_to_the_ahead_one():
    text = OSV83.replace('group = "bow"', 'group = "bow"\nmax_astern_thrust_n = 1.5e5', 1)
    v = vessel_from_text(text, "osv.toml")
    assert v.warnings == ()  # contract 1.2's key: known, not "ignored"
    assert v.thrusters[0].astern_n == 1.5e5 and v.thrusters[1].astern_n == v.thrusters[1].max_thrust_n
    with pytest.raises(VesselFileError, match=r"thrusters\[0\].max_astern_thrust_n must be 0 or more"):
        vessel_from_text(text.replace("1.5e5", "-1.0"), "osv.toml")
    assert vessel_from_text(text.replace("1.5e5", "0.0"), "osv.toml").thrusters[0].astern_n == 0.0  # one way only
