"""The sequential test of a thruster's loss (fdi/glr.py) on synthetic equation errors with a known answer."""

import numpy as np

from dpfdi_batch.fdi.glr import loss_evidence, loss_limit, prediction

DT = 0.5
N = 7200  # one hour


def _scene(seed: int, loss_at: int | None, share: float = 0.5, thruster: int = 1):
    """Three thrusters pushing along different body axes with slowly changing commands, a drift of 120 s memory and
    white noise on the equation error; thruster `thruster` loses `share` of its force from sample `loss_at`."""
    rng = np.random.default_rng(seed)
    t = np.arange(N) * DT
    forces = np.zeros((3, N, 3))
    forces[0, :, 0] = 40e3 + 10e3 * np.sin(2 * np.pi * t / 900.0)  # a main propeller: surge
    forces[1, :, 1] = 30e3 + 8e3 * np.sin(2 * np.pi * t / 600.0 + 1.0)  # a bow tunnel: sway and yaw
    forces[1, :, 2] = 30.0 * forces[1, :, 1]
    forces[2, :, 1] = -20e3 + 6e3 * np.sin(2 * np.pi * t / 700.0 + 2.0)  # a stern tunnel
    forces[2, :, 2] = -30.0 * forces[2, :, 1]
    drift = np.zeros((N, 3))
    phi = np.exp(-DT / 120.0)
    kick = rng.normal(size=(N, 3)) * np.array([2e3, 3e3, 6e4]) * np.sqrt(1 - phi**2)
    for k in range(1, N):  # a test fixture of one hour, not the tool's path
        drift[k] = phi * drift[k - 1] + kick[k]
    err = drift + rng.normal(size=(N, 3)) * np.array([3e3, 3e3, 9e4])
    if loss_at is not None:
        err[loss_at:] -= share * forces[thruster, loss_at:]
    return err, forces


def test_a_loss_is_found_soon_on_the_right_thruster_and_onset():
    err, forces = _scene(1, loss_at=4000)
    usable = np.ones(N, dtype=bool)
    ev = loss_evidence(err, forces, usable, DT, memory_s=60.0, horizon_s=240.0, grid_s=5.0)
    limit = loss_limit(ev, usable, 6.0)
    hits = ev.crossings(limit)
    assert len(hits) and 4000 <= hits[0] <= 4000 + int(30 / DT)  # within 30 s of the onset
    assert not np.any(ev.statistic[: 4000] > limit)  # nothing before it
    assert ev.thruster[hits[0]] == 1
    assert abs(int(ev.onset[hits[0]]) - 4000) <= int(10 / DT)


def test_no_alarm_without_a_loss_and_none_for_a_thruster_that_delivers_more():
    usable = np.ones(N, dtype=bool)
    for seed in (2, 3):
        err, forces = _scene(seed, loss_at=None)
        ev = loss_evidence(err, forces, usable, DT, 60.0, 240.0, 5.0)
        assert not len(ev.crossings(loss_limit(ev, usable, 6.0)))
    err, forces = _scene(4, loss_at=4000, share=-0.5)  # the thruster gives 50 % more than commanded
    ev = loss_evidence(err, forces, usable, DT, 60.0, 240.0, 5.0)
    assert not np.any(ev.statistic[4000:] > loss_limit(ev, usable, 6.0))


def test_unusable_samples_add_no_evidence():
    err, forces = _scene(5, loss_at=None)
    usable = np.ones(N, dtype=bool)
    usable[3000:3400] = False
    err[3000:3400] = np.nan  # a gap in the log
    err[3100:3300, 1] = -1e9  # and nonsense inside it
    ev = loss_evidence(err, forces, usable, DT, 60.0, 240.0, 5.0)
    assert np.all(np.isfinite(ev.statistic))
    assert not len(ev.crossings(loss_limit(ev, usable, 6.0)))


def test_the_prediction_follows_a_step_with_its_memory():
    x = np.zeros((2000, 3))
    x[1000:] = 1.0
    p = prediction(x, np.exp(-DT / 60.0))
    assert p[1000, 0] == 0.0  # from the past only
    assert abs(p[1000 + 120, 0] - (1 - np.exp(-1.0))) < 0.02  # one memory (60 s) later


def test_the_detectable_share_is_the_loss_that_reaches_the_limit():
    """A loss of twice the share the test reports as detectable crosses its limit within the horizon on most onsets;
    one of half that share on few; a thruster commanded more is watched more closely."""
    err, forces = _scene(6, loss_at=None)
    usable = np.ones(N, dtype=bool)
    ev = loss_evidence(err, forces, usable, DT, 60.0, 240.0, 5.0)
    limit = loss_limit(ev, usable, 6.0)
    share = ev.detectable_share(limit, usable)
    assert share.shape == (3,) and np.all((share > 0.0) & (share < 1.0)), share
    assert share[0] < share[2]  # the main's 40 kN against the stern tunnel's 20 kN
    H = int(240 / DT)
    crossed = {}
    for factor in (0.5, 2.0):
        hits = 0
        onsets = range(1000, N - H, 1200)
        for k in onsets:
            lossy = err.copy()
            lossy[k:] -= factor * share[1] * forces[1, k:]
            s = loss_evidence(lossy, forces, usable, DT, 60.0, 240.0, 5.0).statistic
            hits += bool(np.any(s[k: k + H] > limit))
        crossed[factor] = hits / len(onsets)
    assert crossed[2.0] >= 0.8 and crossed[0.5] <= 0.2, crossed


def test_the_log_s_first_and_last_half_span_add_no_evidence():
    """The equation error's accelerations are Savitzky-Golay over 20 s, which extrapolates within half of it of a
    log's ends (a ramp of a few MN on a big hull, an alarm at the last sample): there the error is held and the test
    takes no evidence, so its statistic cannot rise over the last 10 s of a log whose velocity comes from the pose."""
    from dpfdi_batch.fdi.calibration import calibrate_voyage
    from dpfdi_batch.fdi.detection import EQUATION_SMOOTH_S, equation_interior
    from dpfdi_batch.fdi.methods import METHODS
    from dpfdi_batch.runner import load_voyage

    from ..conftest import sample_path

    voyage = load_voyage(sample_path("vessel_style_main_port"))[0]
    assert voyage.velocity_source == "derived from pose"
    cal = calibrate_voyage(voyage, METHODS["default"])
    inside = equation_interior(len(voyage.t_s), voyage.dt)
    half = int(round(EQUATION_SMOOTH_S / 2 / voyage.dt))
    assert not inside[:half].any() and not inside[-half:].any() and inside[half:-half].all()
    tail = cal.loss.statistic[-half - 1:]
    assert np.all(tail == tail[0])
    assert np.all(cal.err[-half:] == cal.err[-half - 1]) and np.all(cal.err[:half] == cal.err[half])


def _waves(seed: int, amplitude: np.ndarray) -> np.ndarray:
    """First-order wave load on the equation error: a sum of components with periods of 6-14 s and random phases."""
    rng = np.random.default_rng(seed)
    t = np.arange(N) * DT
    periods = rng.uniform(6.0, 14.0, size=40)
    phases = rng.uniform(0, 2 * np.pi, size=(40, 3))
    wave = np.sin(2 * np.pi * t[:, None, None] / periods[None, :, None] + phases[None]).sum(axis=1)
    return wave / wave.std(axis=0) * amplitude


def test_the_low_pass_finds_a_loss_under_wave_frequency_loads():
    """Where the equation error holds a wave-frequency load twenty times its noise (a big hull in a sea), the test on
    the raw error rises no higher in the minute after a loss than it did before it, so no limit tells them apart; on
    the error low-passed over 30 s it crosses its limit within that minute, on the right thruster, and never before."""
    from dpfdi_batch.fdi.calibration import sequential_test
    from dpfdi_batch.fdi.methods import MethodConfig

    minute = int(60 / DT)
    for seed in (7, 8):
        err, forces = _scene(seed, loss_at=4000)
        err = err + _waves(seed, np.array([20e3, 30e3, 9e5]))
        usable = np.ones(N, dtype=bool)
        before = np.arange(N) < 4000 - minute
        raw, _ = sequential_test(err, forces, DT, usable, before,
                                 MethodConfig("raw", glr_ratio=8.0, glr_memory_s=60.0))
        assert raw.statistic[4000:4000 + minute].max() <= raw.statistic[before].max()
        config = MethodConfig("low-passed", glr_ratio=8.0, glr_memory_s=60.0, glr_smooth_s=30.0)
        ev, limit = sequential_test(err, forces, DT, usable, before, config)
        hits = ev.crossings(limit)
        assert len(hits) and 4000 <= hits[0] <= 4000 + minute, hits[:3]
        assert ev.thruster[hits[0]] == 1


def test_two_tests_alarms_merge_in_the_order_known_each_deaf_for_its_own_memory_after_an_episode():
    """The fast test (quiet 60 samples after an episode) and the slow one (quiet 720): merged in time; after an
    episode ending at 1000 the fast test's alarm with an onset at 1100 counts, the slow one's at 1200 does not."""
    from dpfdi_batch.fdi.detection import NO_END, SequentialAlarms

    fast = SequentialAlarms(np.array([500, 1150]), np.array([480, 1100]), np.array([60, 60]), ("sequential test",) * 2)
    slow = SequentialAlarms(np.array([300, 1250, 2000]), np.array([250, 1200, 1900]), np.array([720, 720, 720]),
                            ("slow sequential test",) * 3)
    both = SequentialAlarms.merged([fast, slow])
    assert both.at.tolist() == [300, 500, 1150, 1250, 2000] and both.onset.tolist() == [250, 480, 1100, 1200, 1900]
    assert [both.name(i) for i in range(5)] == ["slow sequential test", "sequential test", "sequential test",
                                                "slow sequential test", "slow sequential test"]  # each says its test
    assert both.next(0, NO_END) == 0
    assert both.next(1001, 1000) == 2  # the fast one: 1100 >= 1000 + 60
    assert both.next(1151, 1000) == 4  # the slow one at 1250 is deaf (1200 < 1720); the one at 2000 is not


def test_the_statistic_is_the_largest_over_thrusters_and_onsets_of_the_direct_sum():
    """The loop over the horizon's offsets (every thruster and onset at once, in reused buffers) against the statistic
    summed directly for each onset on the grid and each sample up to the horizon after it, on a short log with a
    loss and unusable samples: the same largest statistic, thruster and onset at every sample."""
    from dpfdi_batch.fdi.glr import MAX_LOSS, innovations

    err, forces = _scene(3, 300, share=0.7, thruster=2)
    n, grid, H = 800, 10, 60
    err, forces = err[:n], forces[:, :n]
    usable = np.ones(n, dtype=bool)
    usable[500:530] = False
    ev = loss_evidence(err, forces, usable, DT, 60.0, H * DT, grid * DT)
    c = float(np.exp(-DT / 60.0))
    nu = innovations(err, usable, c)[0]
    w = 1.0 / (1.4826 * np.median(np.abs(nu[usable] - np.median(nu[usable], axis=0)), axis=0)) ** 2
    best, who, when = np.zeros(n), np.full(n, -1), np.zeros(n, dtype=int)
    for j, f in enumerate(forces):
        innovation, predicted = innovations(f, usable, c)
        for k in range(0, n, grid):
            h = np.arange(min(H, n - k))
            rho = innovation[k + h] + (c**h)[:, None] * predicted[k] * usable[k + h, None]  # what the mean forgot
            x = -np.cumsum((rho * (nu[k + h] * w)).sum(axis=1))
            y = np.cumsum((rho * rho) @ w)
            a = np.clip(x / np.maximum(y, 1e-300), 0.0, MAX_LOSS)
            stat = 2.0 * a * x - a * a * y
            better = stat > best[k + h]
            best[k + h[better]], who[k + h[better]], when[k + h[better]] = stat[better], j, k
    assert np.allclose(ev.statistic, best, rtol=1e-9, atol=1e-9)
    clear = ev.statistic > 1.0
    assert clear.sum() > 100 and (ev.thruster[clear] == who[clear]).mean() > 0.99
    assert (ev.onset[clear] == when[clear]).mean() > 0.99
    after = slice(300 + grid, 300 + H)  # the loss in the horizon: its thruster, its onset to the grid
    assert (ev.thruster[after] == 2).all() and (np.abs(ev.onset[after] - 300) <= grid).all()
