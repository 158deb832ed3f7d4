"""Detection near the start of a log: the bias learns only from the past, and its short past widens the limit."""

from dataclasses import replace

import numpy as np
import pytest

from benchmarks.fdi.matrix import matrix_case
from benchmarks.fdi.run import CANDIDATES, load_case
from dpfdi_batch.errors import PipelineFileError
from dpfdi_batch.evaluation import TrueFailure, match
from dpfdi_batch.fdi.analysis import analyze_voyage
from dpfdi_batch.fdi.detection import SEQUENTIAL_LOOKAHEAD_S, short_past_scale, trailing_bias
from dpfdi_batch.fdi.methods import METHODS
from dpfdi_batch.ingest import build_voyage
from dpfdi_batch.logio import read_log
from dpfdi_batch.resources import scenario_path
from dpfdi_batch.simulator import parse_scenario, resolve_vessel, write_simulated_log
from dpfdi_batch.tomlfile import read_toml

from ..conftest import sample_path


def test_an_early_window_does_not_learn_the_bias_from_a_failure_after_it():
    err = np.zeros((1000, 3))
    err[100:, 1] = 1.0  # a missing force from sample 100 on
    usable = np.ones(1000, dtype=bool)
    starts = np.array([0, 60, 90, 400])
    old = trailing_bias(err, usable, starts, memory=300)
    new = trailing_bias(err, usable, starts, memory=300, least=50)
    assert old[1, 1] > 0.6  # the log's first 300 samples: two thirds of them after the failure
    assert new[1, 1] == 0.0 and new[2, 1] == 0.0  # only the samples before the window
    assert new[0, 1] == 0.0  # the first window: the log's first 50 samples
    assert new[3, 1] == old[3, 1] == 1.0  # a full past: the same as before


def test_the_limit_widens_as_the_past_shrinks():
    valid = np.ones(1000, dtype=bool)
    valid[:100] = False  # a gap at the start: no past there either
    scale = short_past_scale(valid, np.array([0, 100, 250, 400, 900]), memory=300, margin=1.0)
    assert scale[0] == scale[1] == 2.0
    assert scale[2] == 1.5
    assert scale[3] == scale[4] == 1.0


def test_a_failure_three_minutes_into_a_log_is_found_after_its_onset(tmp_path):
    """bow2 dies 150 s after the first sample: the first windows have no fault-free past to learn the current
    from, and before this rule the bias of the log's first 300 s held the failure (missed, and an alarm before it)."""
    doc, _ = read_toml(scenario_path("bow2_early"), PipelineFileError, "scenario")
    doc["scenario"].update(duration_s=1200.0, seed=131)
    doc["failures"] = [{"thruster": "bow2", "onset_s": 150.0, "effectiveness": 0.0}]
    doc["current"] = {"speed_mps": 0.5, "to_deg": 200.0}
    vessel, text = resolve_vessel("osv83")
    path = tmp_path / "early.mcap"
    write_simulated_log(parse_scenario(doc, "bow2_at_150s"), "", vessel, text, path)
    analysis = analyze_voyage(build_voyage(read_log(path), vessel), METHODS["default"])
    episodes = [{"detected_at_s": e.detected_at_s, "ended_at_s": e.ended_at_s, "group": e.group,
                 "thruster": e.thruster, "probabilities": e.probabilities} for e in analysis.episodes]
    matched, false_alarms, _ = match(episodes, [TrueFailure("bow2", "bow", 150.0, None, 0.0)])
    assert false_alarms == 0, episodes
    assert matched[0] is not None, episodes
    assert 150.0 <= matched[0]["detected_at_s"] <= 150.0 + 90.0 and matched[0]["group"] == "bow"


def test_a_thruster_back_is_not_taken_for_a_second_failure(tmp_path):
    """bow2 dies at 1558 s and comes back at 1969 s in 15 m/s wind and current; the episode's end lags the return,
    and the second-failure search, with bow2 still dead in its model, took the return for a stern failure."""
    case = matrix_case("tune", "osv83-any-bow2-total-w15-current-s1")
    _, _, voyage = load_case(case, tmp_path)  # simulated into tmp_path
    # with the default of when this was found (a Fourier-form wind fit, min_explained 0.5) the episode lasted long
    # enough for the phantom, and the phantom explained enough to stand
    fourier = CANDIDATES["default, Fourier-form fit"]
    for config in (METHODS["default"], fourier):
        found = [(e.detected_at_s, e.group) for e in analyze_voyage(voyage, config).episodes]
        assert any(1558.3 <= t <= 1558.3 + 60.0 and g == "bow" for t, g in found), found
        assert not any(1558.3 <= t <= 2400.0 and g != "bow" for t, g in found), found
    before = analyze_voyage(voyage, replace(fourier, later_unless_back=False)).episodes
    assert any(1900.0 <= e.detected_at_s <= 2100.0 and e.group == "stern" for e in before)  # what the rule removes


def test_an_episode_ends_at_the_return_though_its_windows_never_settle(tmp_path):
    """stern1 dies at 2728 s and is back at 3312 s in 10 m/s wind and current. After the return the healthy model,
    with the bias frozen at the onset, still does not fit, but no worse than the failure: the episode ends there,
    and the bias, restarted after the end, raises nothing in the fault-free rest of the log."""
    case = matrix_case("tune", "osv83-any-stern1-total-w10-current-s1")
    (failure,) = case.doc["failures"]
    _, _, voyage = load_case(case, tmp_path)  # simulated into tmp_path
    (episode,) = analyze_voyage(voyage, METHODS["default"]).episodes
    assert episode.group == "stern"
    assert failure["onset_s"] <= episode.detected_at_s <= failure["onset_s"] + 60.0
    assert episode.ended_at_s is not None and abs(episode.ended_at_s - failure["end_s"]) <= 120.0
    settled = analyze_voyage(voyage, replace(METHODS["default"], end_unsettled=False)).episodes
    assert [e.ended_at_s for e in settled] == [None]  # what the rule changes: it lasted to the log's end


# Permanent failures whose episode an earlier end rule closed with the thruster still dead: (case, the failed group,
# the latest detection after onset, the rule before), each a field of the default set back.
PERMANENT_LOSSES = {
    # stern1 dead for good from 2242 s, 10 m/s wind, calm water. Judged in any window, the episode ended at 2890 s on
    # nine windows in a row: six where the healthy model fitted as well or better (most likely the wave drift pushing
    # as the lost thrust would have), then three where stern1 was commanded too little for its loss to show (signature
    # under a quarter of the fault-free misfit), taken as evidence too.
    "judged back only where the failure would show": (
        "osv83-any-stern1-total-w10-calm-s1", "stern", 180.0, {"back_min_signature": 0.0}),
    # bow2 dead for good from 2054 s, 15 m/s wind and current. From about 2720 s nine windows in a row where its loss
    # would have shown fitted the healthy model nearly as well as the failure (the failure's misfit at least 0.8 of
    # it): judged at that ratio, as a passing alarm is, the episode ended there.
    "a standing episode ends only where the failure fits no better": (
        "osv83-any-bow2-total-w15-current-s2", "bow", 60.0, {"standing_back_ratio": 0.0}),
}


@pytest.mark.parametrize("rule", list(PERMANENT_LOSSES))
def test_a_thruster_still_dead_is_not_judged_back(tmp_path, rule):
    """With the default's end rule each of these episodes lasts to the log's end; with the rule before, it ended."""
    name, group, within_s, before = PERMANENT_LOSSES[rule]
    case = matrix_case("tune", name)
    (failure,) = case.doc["failures"]
    assert "end_s" not in failure  # permanent
    _, _, voyage = load_case(case, tmp_path)  # simulated into tmp_path
    (episode,) = analyze_voyage(voyage, METHODS["default"]).episodes
    assert episode.group == group and episode.ended_at_s is None
    assert failure["onset_s"] <= episode.detected_at_s <= failure["onset_s"] + within_s
    ended = analyze_voyage(voyage, replace(METHODS["default"], **before)).episodes
    assert ended[0].group == group and ended[0].ended_at_s is not None  # what the rule changes


def test_a_passing_alarm_is_judged_over_at_the_lenient_ratio(tmp_path):
    """stern2 dies for good at 1292 s in 15 m/s wind and current. An alarm at about 380 s fits the healthy model nearly
    as well as any failure again within the least episode length and stays a passing disturbance. Asked for the
    standing episodes' stronger evidence of a return (the failure fitting no better at all), it lasted past that
    length and stood as a false alarm: the stricter ratio is for the end of an episode that stands only."""
    case = matrix_case("tune", "osv83-any-stern2-total-w15-current-s1")
    (failure,) = case.doc["failures"]
    _, _, voyage = load_case(case, tmp_path)  # simulated into tmp_path
    # the alarm is the windows' accumulated evidence, naming no group: since 2026-12-25 (evidence_needs_group) the
    # default rejects it outright; the rule for passing alarms is looked at without that
    assert not any(e.detected_at_s < failure["onset_s"] for e in analyze_voyage(voyage, METHODS["default"]).episodes)
    lenient = replace(METHODS["default"], evidence_needs_group=False)
    a = analyze_voyage(voyage, lenient)
    assert [e.group for e in a.episodes] == ["stern"] and a.episodes[0].detected_at_s >= failure["onset_s"]
    assert any(300.0 <= e.detected_at_s <= 450.0 for e in a.transients), a.transients
    strict = analyze_voyage(voyage, replace(lenient, back_ratio=1.0)).episodes
    assert any(e.detected_at_s < failure["onset_s"] for e in strict)  # what judging passing alarms so would do


def test_an_alarm_over_soon_stays_a_transient_though_its_thruster_then_shows_little(tmp_path):
    """PSV-5, stern tunnel dead from 2808 s in calm water: an alarm at 667 s (the forward azimuth) fits the healthy
    model again from 850 s. With the signature asked of every window (a first trial of the rule), windows of that
    run where the azimuth's loss would hardly have shown broke it, the alarm lasted to 920 s, past the least
    episode length, and stood as a false alarm; an alarm that windows of any signature end that soon stays a
    transient."""
    case = matrix_case("unseen", "psv5-any-stern-total-w12-calm-s8")
    _, _, voyage = load_case(case, tmp_path)  # simulated into tmp_path
    default = analyze_voyage(voyage, METHODS["default"])  # since 2026-12-25 that alarm (accumulated evidence
    assert [e.group for e in default.episodes] == ["stern"] and not default.transients  # naming no group) is none
    a = analyze_voyage(voyage, replace(METHODS["default"], evidence_needs_group=False))
    assert [e.group for e in a.episodes] == ["stern"] and a.episodes[0].detected_at_s > 2808.5
    assert [(round(e.detected_at_s), round(e.ended_at_s)) for e in a.transients] == [(667, 850)]


def test_an_episode_rejected_once_its_end_is_known_leaves_the_scan_to_find_the_next():
    """The `final` check sees each episode with its end: a blip one window long is dropped there, and the scan goes
    on to find the lasting excursion after it (the windows of a blip and of a failure look alike at their first
    alarm)."""
    from dpfdi_batch.fdi.detection import AlarmRule, Threshold, detect_episodes

    S, step = 5, 5
    starts = np.arange(0, 500, step)
    level = np.zeros(len(starts))
    level[10] = 2.0  # one window over the limit, then clean
    level[50:] = 2.0  # over the limit from window 50 to the end
    threshold = Threshold(0.0, 1.0, 1.0, 1.0, np.ones(S))

    def residual_fn(st, bias):
        return np.repeat(level[np.searchsorted(starts, st)][:, None], S, axis=1)

    rule = AlarmRule(reference=0.7, cusum_limit=0.3, end_after=3)
    _, kept = detect_episodes(residual_fn, starts, threshold, step, S, rule)
    assert [sp.first for sp in kept] == [10, 50] and kept[0].end_sample is not None

    def final(span, verdicts):
        return span.end_sample is None or span.end_sample - span.detected_sample >= 30

    _, spans = detect_episodes(residual_fn, starts, threshold, step, S, rule, final=final)
    assert [sp.first for sp in spans] == [50] and spans[0].end_sample is None


def test_a_trip_is_one_episode_and_a_later_failure_over_too_soon_is_none(tmp_path):
    """stern2 trips at 314.5 s and is back at 541 s (10 m/s wind, current; a `trips` case). The episode outlasts the
    return, and the second-failure search took the return for a bow failure from 688 s to the episode's end at
    840 s: 151 s, under the least episode length that the main scan's episodes must outlast, so no episode."""
    case = matrix_case("trips", "osv83-trip-stern2-w10-current-s6")
    (failure,) = case.doc["failures"]
    _, _, voyage = load_case(case, tmp_path)  # simulated into tmp_path
    (episode,) = analyze_voyage(voyage, METHODS["default"]).episodes
    assert episode.group == "stern" and failure["onset_s"] <= episode.detected_at_s <= failure["onset_s"] + 60.0
    incident = analyze_voyage(voyage, replace(METHODS["default"], min_duration_s=60.0)).episodes
    assert [e.group for e in incident] == ["stern", "bow"]  # what the rule removes, where 60 s is the least


def test_the_sequential_test_finds_a_dead_thruster_sooner_than_the_windows():
    """Sample logs: bow2 dead from 400 s (inside the first 20 minutes), stern1 and main_port from 1500 s. The
    sequential test of a loss (fdi/glr.py) raises each alarm within 30 s of the onset (19.0, 16.5 and 29.0 s on
    2026-12-15), the windows alone 24.5, 41.5 and 56.5 s after it; the group isolated is the same either way. The
    equation error's velocities and accelerations are centred fits over 20 s, so the test's statistic at t already
    holds the log to t + 10 s: each alarm is dated then, as a log read live would have it, never before the onset
    (dated at the crossing, a 20 s memory put alarms up to 10 s ahead of onsets on the tuning seeds)."""
    vessel, _ = resolve_vessel("osv83")
    windows_only = replace(METHODS["default"], glr_ratio=0.0)
    for name, onset, group in (("bow2_early", 400.0, "bow"), ("stern1_total", 1500.0, "stern"),
                               ("main_port_total", 1500.0, "main")):
        voyage = build_voyage(read_log(sample_path(name)), vessel)
        analysis = analyze_voyage(voyage, METHODS["default"])
        ep = analysis.episodes
        late = analyze_voyage(voyage, windows_only).episodes
        assert len(ep) == len(late) == 1 and ep[0].group == late[0].group == group, name
        assert ep[0].span.alarm == "sequential test" and late[0].span.alarm != "sequential test"
        cal = analysis.calibration
        crossed = voyage.t_s[cal.loss.crossings(cal.loss_limit)]
        first = crossed[crossed >= onset - SEQUENTIAL_LOOKAHEAD_S][0]
        assert ep[0].detected_at_s == pytest.approx(first + SEQUENTIAL_LOOKAHEAD_S, abs=voyage.dt), name
        assert onset < ep[0].detected_at_s <= onset + 30.0, (name, ep[0].detected_at_s)
        assert late[0].detected_at_s >= ep[0].detected_at_s + 5.0, (name, late[0].detected_at_s)
        assert ep[0].onset_s is not None and abs(ep[0].onset_s - onset) <= 30.0


def test_an_alarm_of_accumulated_evidence_alone_stands_only_where_its_isolation_decides_a_group():
    """evidence_needs_group: windows' evidence alone (no window over its limit) whose failure modes pick out no group
    (three thrusters far apart at p = 0.4 / 0.35 / 0.25) is a disturbance; the same alarm with a decided group stands,
    and so does a window-limit alarm with no group decided."""
    from types import SimpleNamespace

    from dpfdi_batch.fdi.analysis import _Judge
    from dpfdi_batch.fdi.detection import EpisodeSpan, WindowVerdicts
    from dpfdi_batch.fdi.isolation import Isolation

    def judge(config, p):
        j = object.__new__(_Judge)
        j.config, j.dt = config, 0.5
        j.voyage = SimpleNamespace(vessel=SimpleNamespace(groups=("bow", "port", "stbd")))
        iso = Isolation(np.array(p), np.full(3, 0.5), np.zeros(3), 2.0, np.zeros((3, 2)), np.zeros(2))  # explains 75 %
        j.isolate = lambda span, verdicts: iso
        return j

    verdicts = WindowVerdicts(np.arange(10) * 20, np.zeros((10, 5)), np.full(10, 0.9), np.full(10, -1),
                              np.zeros((10, 3)), np.ones(10))
    evidence = EpisodeSpan(2, 5, 100, None, alarm="window evidence")
    limit = replace(evidence, alarm="window limit")
    rule = replace(METHODS["default"], evidence_needs_group=True, gain_grid=())
    spread, decided = [0.4, 0.35, 0.25], [0.9, 0.05, 0.05]
    assert not judge(rule, spread).confirmed(evidence, verdicts)
    assert judge(rule, decided).confirmed(evidence, verdicts)
    assert judge(rule, spread).confirmed(limit, verdicts)
    assert judge(replace(rule, evidence_needs_group=False), spread).confirmed(evidence, verdicts)


def test_a_rejected_candidate_costs_its_own_span_not_the_rest_of_the_log(monkeypatch):
    """Each candidate alarm is judged with its frozen bias only as far as its end needs: forty rejected blips in a
    long log judge about the log's windows once more in all, not forty times; what the scan finds is what judging
    every later window at once finds (FIRST_JUDGED as large as the log)."""
    import dpfdi_batch.fdi.detection as det
    from dpfdi_batch.fdi.detection import AlarmRule, Threshold, detect_episodes

    S, step = 5, 5
    starts = np.arange(0, 20000, step)
    B = len(starts)
    level = np.zeros(B)
    blips = np.arange(50, 3500, 85)
    level[blips] = 2.0  # one window over the limit each: disturbances that confirm rejects
    level[3600:3700] = 2.0  # a failure that lasts 100 windows and is kept
    threshold = Threshold(0.0, 1.0, 1.0, 1.0, np.ones(S))
    judged = []

    def residual_fn(st, bias):
        judged.append(len(st))
        return np.repeat((level[np.searchsorted(starts, st)] + 0.01 * bias[:, 0])[:, None], S, axis=1)

    def bias_fn(st, excluded, restarted=False):
        return np.tile([[1.0, 0.0, 0.0]], (len(st), 1)) * (1.0 + excluded[:1].sum())

    def confirm(span, verdicts):
        return span.last - span.first > 5

    rule = AlarmRule(reference=0.7, cusum_limit=0.0, end_after=3)
    lazy_v, lazy = detect_episodes(residual_fn, starts, threshold, step, S, rule, bias_fn, confirm)
    lazy_cost = sum(judged)
    monkeypatch.setattr(det, "FIRST_JUDGED", B)
    judged.clear()
    full_v, full = detect_episodes(residual_fn, starts, threshold, step, S, rule, bias_fn, confirm)
    assert [(sp.first, sp.last, sp.end_sample) for sp in lazy] == [(sp.first, sp.last, sp.end_sample)
                                                                   for sp in full] == [(3600, 3699, 18500)]
    assert np.array_equal(lazy_v.ratio_max, full_v.ratio_max) and np.array_equal(lazy_v.bias, full_v.bias)
    assert lazy_cost < 3 * B and 5 * lazy_cost < sum(judged)  # before: the rest of the log again per blip
