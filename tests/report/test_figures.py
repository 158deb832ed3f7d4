"""Figures that read on long logs: series thinned to each pixel column's extremes keep every peak and gap, and
a log of several hours gets an overview per window plus zooms on the episode and on the worst other stretch."""

import numpy as np
import pytest

from dpfdi_batch.report.decimate import COLUMNS, extremes, minmax
from dpfdi_batch.report.figures import LONG_LOG_S, ZOOM_S, zoom_targets
from dpfdi_batch.runner import analyze_file

from ..conftest import make_log


def test_minmax_keeps_every_peak_and_gap_of_a_long_series():
    rng = np.random.default_rng(5)
    t = np.arange(500_000) * 0.1
    y = rng.normal(size=(t.size, 2))
    spikes = rng.choice(t.size, 40, replace=False)
    y[spikes, 0] = 50 + np.arange(40)  # one-sample spikes, each a different height
    y[200_000:203_000] = np.nan  # a gap of about nine columns
    tt, yy = minmax(t, y)
    assert len(tt) <= 2 * COLUMNS and yy.shape == (len(tt), 2)
    assert set(np.round(y[spikes, 0])) <= set(np.round(yy[:, 0]))  # every spike drawn at its height
    assert np.nanmin(yy[:, 1]) == np.nanmin(y[:, 1]) and np.nanmax(yy[:, 1]) == np.nanmax(y[:, 1])
    inside = (tt > t[200_100]) & (tt < t[202_900])
    assert inside.any() and np.isnan(yy[inside]).all()  # the gap stays a gap
    short = np.arange(100.0)
    ts, ys = minmax(short, short)
    assert np.array_equal(ts, short) and np.array_equal(ys, short)  # a short series is drawn as it is


def test_track_thinning_keeps_the_largest_excursion():
    rng = np.random.default_rng(6)
    t = np.arange(200_000) * 0.5
    x, y = rng.normal(size=t.size), rng.normal(size=t.size)
    x[123_456], y[123_456] = 9.0, -7.0  # the drift-off a reader must see
    keep = extremes(t, x, y)
    assert 123_456 in keep and len(keep) <= 2 * COLUMNS and np.all(np.diff(keep) > 0)


@pytest.fixture(scope="module")
def long_log(tmp_path_factory):
    """Three hours with a dead stern thruster from 9000 s: a night in miniature."""
    tmp = tmp_path_factory.mktemp("long")
    log = make_log(tmp / "three_hours.mcap", scenario={"duration_s": 10800.0, "seed": 21},
                   wind={"speed_mps": 14.0, "from_deg": 70.0},
                   failures=[{"thruster": "stern1", "onset_s": 9000.0, "effectiveness": 0.0}])
    return tmp, analyze_file(log, tmp / "out", annotated=False)


def test_a_long_log_gets_an_overview_and_a_zoom_on_its_episode(long_log):
    tmp, result = long_log
    analysis, summary = result.analysis, result.summary
    assert analysis.voyage.duration_s > LONG_LOG_S
    first = summary["episodes"][0]
    assert 9000 <= first["detected_at_s"] <= 9120 and first["group"] == "stern"
    targets = zoom_targets(analysis)
    assert targets[0][1] <= first["detected_at_s"] <= targets[0][2] and targets[0][2] - targets[0][1] <= ZOOM_S
    assert targets[-1][0].startswith("worst stretch outside the episodes")
    lo, hi = targets[-1][1], targets[-1][2]
    assert hi < 9000 - analysis.method.window_s or lo > 9000 + ZOOM_S  # not in the episode
    page = (tmp / "out" / "three_hours.report.html").read_text()
    assert "id='fig-zooms'" in page and "id='fig-residual'" in page


def test_the_detection_overview_s_legend_sits_above_every_line():
    """The overview's legend (windows, both sequential tests, alarm level, episodes, detections and, with --from/--to,
    the part not judged: three rows) is drawn over the axis's headroom, never over a line of the data, and within the
    axis's width."""
    from dpfdi_batch.fdi.analysis import analyze_voyage
    from dpfdi_batch.fdi.methods import METHODS
    from dpfdi_batch.report.figures import _shade_episodes, _window_peaks, overview_legend, pyplot
    from dpfdi_batch.runner import load_voyage

    from ..conftest import sample_path

    analysis = analyze_voyage(load_voyage(sample_path("bow_two_episodes"))[0], METHODS["default"],
                              detect_between=(600.0, 2800.0))
    plt = pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(11, 6.4), sharex=True)
    top = axes[0]
    _window_peaks(top, analysis)
    _shade_episodes(top, analysis, float(analysis.voyage.t_s[-1]))
    legend = overview_legend(top)  # as residual_figure draws it
    fig.canvas.draw()
    bottom = top.transData.inverted().transform((0.0, legend.get_window_extent().y0))[1]
    lines = [ln for ln in top.get_lines() if len(ln.get_ydata()) > 2]
    assert len(lines) >= 3  # the windows and both sequential tests
    assert max(float(np.nanmax(ln.get_ydata())) for ln in lines) < bottom
    box, axis_box = legend.get_window_extent(), top.get_window_extent()
    assert len(legend.get_texts()) == 7, [t.get_text() for t in legend.get_texts()]
    assert box.x1 <= axis_box.x1 and box.x0 >= axis_box.x0
    assert "not judged (outside --from/--to)" in [t.get_text() for t in legend.get_texts()]
    plt.close(fig)


def test_thrusters_with_one_command_are_one_line_and_only_what_an_episode_found_is_marked():
    """A pair the allocation drives alike is one line, so no line hides under another; a group found with its
    thruster undecided is said so, not that each of its thrusters was isolated; a named thruster is named."""
    from dpfdi_batch.report.figures import command_lines

    t = np.linspace(0.0, 600.0, 601)
    bow = 50e3 * np.sin(t / 60.0)
    thrust = np.stack([bow, bow + 10.0, 80e3 * np.cos(t / 90.0), 20e3 + 0 * t], axis=1)
    thrust[100:110, 1] = np.nan  # a gap in one of the pair does not split it
    names, groups = ("bow1", "bow2", "main", "stern"), ("bow", "bow", "main", "stern")
    lines = command_lines(thrust, names, groups, named=set(), found_groups={"bow"})
    assert [ln[0] for ln in lines] == [[0, 1], [2], [3]]
    assert lines[0][1] == "bow1 = bow2 (one command), bow group found, thruster undecided" and lines[0][2]
    assert "isolated" not in " ".join(ln[1] for ln in lines) and not lines[1][2]
    named = command_lines(thrust, names, groups, named={"main"}, found_groups=set())
    assert named[1][1] == "main, named in an episode" and named[1][2] and not named[0][2]
    apart = thrust.copy()
    apart[300:, 1] = 0.0  # the pair driven apart (one of them stopped) is two lines
    assert [ln[0] for ln in command_lines(apart, names, groups, set(), set())] == [[0], [1], [2], [3]]


def test_health_through_the_log_draws_an_undecided_pair_as_the_failed_one_not_two_at_half():
    """A total loss of one of a pair, thruster undecided (p = 0.52 / 0.48): the expectation is about half for each,
    which no thruster delivered; the figure draws one line for the pair at the failed one's share while the episode
    lasts, and every other thruster as it was."""
    from types import SimpleNamespace

    from dpfdi_batch.report.figures import through_log_lines

    t = np.arange(0.0, 1000.0, 1.0)
    timeline = np.ones((len(t), 3))
    timeline[400:700, 0], timeline[400:700, 1] = 0.48, 0.52
    episode = SimpleNamespace(thruster=None, group="bow", effectiveness=0.0, onset_s=400.0, detected_at_s=420.0,
                              ended_at_s=700.0)
    lines = through_log_lines(timeline, ("bow1", "bow2", "main"), ("bow", "bow", "main"), [episode], t)
    assert [label for _, label, _ in lines] == ["bow1 or bow2 (the failed one; undecided which)", "main"]
    pair = lines[0][0]
    assert np.all(pair[400:700] == 0.0) and np.all(pair[:400] == 1.0) and np.all(pair[700:] == 1.0)
    assert np.array_equal(lines[1][0], timeline[:, 2])
    named = SimpleNamespace(**{**vars(episode), "thruster": "bow1"})
    assert [label for _, label, _ in through_log_lines(timeline, ("bow1", "bow2", "main"), ("bow", "bow", "main"),
                                                       [named], t)] == ["bow1", "bow2", "main"]


def test_the_replay_s_track_panel_is_scaled_to_the_measured_track_not_to_a_replay_that_drifts_away():
    """A measured track of a metre beside a healthy-vessel replay 120 m away: the panel keeps the measured track
    readable (at least 5 m each way, its farthest point with a margin); a drift-off of 10 m is all in view."""
    from dpfdi_batch.report.figures import REPLAY_TRACK_MIN_M, replay_track_half_width

    rng = np.random.default_rng(1)
    small = rng.normal(0.0, 0.3, (600, 2))
    assert replay_track_half_width(small) == REPLAY_TRACK_MIN_M
    drift = np.column_stack([np.linspace(0.0, 10.0, 600), np.zeros(600)])
    assert 10.0 < replay_track_half_width(drift) < 15.0


def test_capability_cases_with_one_curve_are_one_line():
    """The worst single failure and an episode's failure of the same thruster give the same curve: drawn once, its
    label naming both, so that no line hides under another (as seen in the report of bow_two_episodes)."""
    from dpfdi_batch.report.figures import capability_curves

    intact, worst = np.array([30.0, 29.0, 31.0]), np.array([22.0, 23.0, 24.0])
    curves = capability_curves({"intact": intact, "worst single failure (bow1 lost)": worst,
                                "episode 1: bow group at 0% (as bow1, the worse case)": worst.copy(),
                                "episode 2: stern1 at 40%": np.array([25.0, 26.0, 27.0])})
    assert [label for label, _ in curves] == [
        "intact", "worst single failure (bow1 lost) = episode 1: bow group at 0% (as bow1, the worse case)",
        "episode 2: stern1 at 40%"]
