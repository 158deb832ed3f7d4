"""Named method configurations: the paper's procedure exactly, and the project's default."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from ..model.residual import RESIDUALS
from ..model.windfit import WIND_FORMS, WindFitConfig


@dataclass(frozen=True)
class MethodConfig:
    """Every choice detection and isolation make, in one frozen record; times in s."""

    name: str
    window_s: float = 120.0  # detection window length dt
    step_s: float = 120.0  # window start spacing (paper: windows follow each other)
    residual: str = "paper"  # see residual.RESIDUALS
    threshold: str = "mu_k_sigma"  # mu_k_sigma (paper eq. 7) | envelope
    k: float = 1.0  # paper eq. 7
    envelope_quantile: float = 0.99  # envelope: quantile of the calibration residual at each time into a window
    envelope_median_ratio: float = 0.0  # > 0: that quantile taken as this multiple of the median instead (robust to
    # failure windows among the calibration windows; 2.5: the upper end of that ratio on the tuning fault-free logs)
    envelope_margin: float = 1.5  # envelope: multiple of that quantile that raises an alarm
    envelope_floor_m: float = 0.5
    init: str = "measured"  # measured (paper: r(t0) = 0) | smoothed (Savitzky-Golay state, as a DP observer)
    bias: bool = False  # estimate a slowly varying body-frame force (current, wave drift) from past windows
    bias_memory_s: float = 900.0
    bias_memories: tuple[float, ...] = ()  # candidates for bias_memory_s: the one whose calibration windows the
    # healthy model fits best on the voyage is taken (the drift's own time scale: a wave drift's groups average out
    # over a longer memory than a current that turns); empty: bias_memory_s as given
    bias_least_s: float = 0.0  # > 0: windows with less past than this learn the bias from the log's first
    # bias_least_s, not its first bias_memory_s (which, for a failure in the first minutes, holds the failure)
    bias_short_margin: float = 0.0  # the limit of a window with less than bias_memory_s of past is widened by up
    # to this share (all of it at the log's start): a bias learnt from a short past is less certain
    end_after_clean_windows: int = 1  # an episode ends after this many windows the healthy model explains
    back_ratio: float = 0.0  # > 0: ...and the isolated failure explains no better (its misfit at least this share
    # of the healthy model's): the evidence says the thruster is back
    back_min_signature: float = 0.0  # > 0: ...in windows where the failure would have shown (the mean square of its
    # signature, failed against healthy prediction, at least this share of the fault-free misfit): a thruster
    # commanded near nothing tells nothing of whether it is back
    standing_back_ratio: float = 0.0  # > back_ratio: an episode that stands (not over within min_duration_s) ends
    # only where the failure fits no better than this share of the healthy model's misfit; whether an alarm is a
    # passing disturbance is still judged at back_ratio (a stricter end there turns passing alarms into episodes)
    end_unsettled: bool = False  # with back_ratio: an episode also ends where the healthy model explains its windows
    # as well as the isolated failure though they stay above the reference (the frozen bias gone stale)
    cusum_reference: float = 1.0  # windows above this fraction of the limit add evidence (1.0: paper, none)
    cusum_limit: float = 0.0  # evidence that raises an alarm, in units of the limit
    glr_ratio: float = 0.0  # > 0: an alarm also where the sequential test of a thruster's loss on the equation error
    # (fdi/glr.py) exceeds this multiple of its median over the log, if sooner than the windows raise one
    glr_memory_s: float = 60.0  # the test's drift estimate: an exponential mean of the equation error over this
    glr_horizon_s: float = 240.0  # the test looks for onsets up to this long ago
    glr_grid_s: float = 5.0  # ...on a grid of this spacing
    glr_smooth_s: float = 0.0  # > 0: the test sees the equation error and the commanded forces low-passed over this
    # span (a centred Savitzky-Golay fit, so its alarms are known half the span later): a hull's first-order wave
    # loads, at wave periods, stay out of the evidence and out of the weights its axes get
    slow_glr_ratio: float = 0.0  # > 0: a second sequential test beside the first, its own limit this multiple of
    # its median: the equation error low-passed over slow_glr_smooth_s and a drift memory of slow_glr_memory_s, for a
    # loss under a sea's wave loads that the first (fast, for calm water) test cannot tell from them
    slow_glr_memory_s: float = 120.0
    slow_glr_smooth_s: float = 30.0
    isolation: str = "paper"  # paper (total-loss modes from t_d, eq. 8-9) | posterior (partial-loss grid)
    isolation_horizon_s: float = 120.0  # paper isolation: [t_d, t_d + horizon]
    isolation_windows: int = 6  # posterior isolation: at most this many non-overlapping windows
    episode_isolation_windows: int = 0  # > isolation_windows: the isolation reported for an episode lasting to the
    # log's end takes up to this many of its windows (to a later failure), not only the first ones; past the first
    # isolation_windows each mode takes the bias learnt with it in the model (the frozen one goes stale)
    effectiveness_grid: tuple[float, ...] = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9)
    window_dof: float = 0.25  # posterior isolation: independent samples per window, scales the likelihood
    model_error: float = 0.15  # posterior isolation: relative model error on a failure's signature
    decide_probability: float = 0.6  # name a thruster only when its probability reaches this
    min_explained: float = 0.0  # reject an alarm unless the best failure mode removes this share of the misfit
    evidence_needs_group: bool = False  # reject an alarm raised by the windows' accumulated evidence alone (no window
    # over its limit, no sequential test) unless its isolation decides a group (decide_probability)
    cusum_min_duration_s: float = 0.0  # reject an alarm raised by CUSUM alone that is over sooner than this
    min_duration_s: float = 0.0  # reject any episode over sooner than this after its detection (end known, lasting
    # applied; a later failure's too): a passing excursion (wave drift, a gust), not a thruster that is down; earlier
    # calibration passes keep such episodes all the same, to leave them out of the next calibration
    excursion_episodes: bool = False  # with min_duration_s: an alarm during which the vessel went 3 m or 3 deg off
    # station (fdi/excursion.py) is an episode however soon it is over, never only a shorter alarm
    confirm_final: bool = False  # check an episode's confirmation (min_explained, gain_grid) again on its final span,
    # whose isolation is the one reported, not only on the windows of the first alarm
    later_failures: bool = False  # look for a second failure while an episode lasts (posterior isolation only)
    later_unless_back: bool = False  # ...and take none where the first thruster back explains the windows as well
    gain_grid: tuple[float, ...] = ()  # posterior: reject an alarm that a thruster delivering these multiples of
    # its command explains better than any loss does (a thruster back while the bias still carries its loss)
    wave_drift: bool = False  # learn a slow wave drift force from the log's wave-frequency motion (model/wavedrift.py)
    # on the calibration's fit span and give it to the model as an input, per axis where it predicts the held-back part
    wave_drift_min_r2: float = 0.1  # ...R^2 on the held-back part that an axis needs to keep it
    wave_drift_axes: tuple[bool, bool, bool] = (True, True, True)  # ...and the axes (surge, sway, yaw) it may take
    wave_drift_glr_ratios: tuple[float, ...] = ()  # (fast, slow): the sequential tests' ratios instead of glr_ratio and
    # slow_glr_ratio on a log whose drift model is used (its sea rough enough to drift); empty: theirs everywhere
    calibration: str = "leading"  # leading (the first calibration_s taken as fault-free) | whole (the whole log,
    # robust to failures inside it: the envelope of the windows under it, then again without the episodes found)
    calibration_passes: int = 2  # whole: calibrate, detect, calibrate without the episodes, detect again
    calibration_s: float = 1200.0  # leading fault-free span: wind fit, then thresholds
    fit_fraction: float = 0.6  # share of the calibration span used to fit; the rest validates
    untrusted_fit: str = "use"  # use | prior: what the model takes when the wind fit is flagged (too short a span,
    # too narrow an angle range): the fit anyway (paper), or its prior (the table row or the vessel's last good fit)
    wind: WindFitConfig = field(default_factory=lambda: WindFitConfig(bias=False))
    wind_model: str = "fitted"  # fitted | none | true (the caller passes the simulator's curves: ablation only)


PAPER = MethodConfig(name="paper")
DEFAULT = replace(
    PAPER, name="default", window_s=60.0, step_s=10.0, calibration="whole", envelope_median_ratio=2.5,
    residual="bow_metres", threshold="envelope", init="smoothed", bias=True,
    isolation="posterior", wind=WindFitConfig(bias=True, form="blendermann"), bias_memory_s=300.0, bias_least_s=60.0,
    bias_short_margin=1.0,
    envelope_margin=1.5, cusum_reference=0.7, cusum_limit=0.3, min_explained=0.6,
    later_failures=True, later_unless_back=True, end_after_clean_windows=9, back_ratio=0.8, back_min_signature=0.25,
    standing_back_ratio=1.0, end_unsettled=True,
    gain_grid=(1.25, 1.5, 2.0), min_duration_s=240.0, episode_isolation_windows=60, glr_ratio=4.5, glr_memory_s=20.0,
    slow_glr_ratio=10.0, slow_glr_memory_s=120.0, slow_glr_smooth_s=30.0,  # 2026-12-22, on the tuning seeds (issue 34)
    evidence_needs_group=True,  # 2026-12-25, on the tuning seeds (issue 34; fdi-*-evidence-group.json)
)
METHODS: dict[str, MethodConfig] = {"paper": PAPER, "default": DEFAULT}

CHOICES = {
    "residual": tuple(RESIDUALS), "threshold": ("mu_k_sigma", "envelope"), "init": ("measured", "smoothed"),
    "isolation": ("paper", "posterior"), "untrusted_fit": ("use", "prior"), "wind_model": ("fitted", "none", "true"),
    "calibration": ("leading", "whole"),
}


def check_config(config: MethodConfig) -> None:
    """Reject a choice no branch knows (a misspelt threshold or isolation name) instead of taking another branch."""
    for name, known in CHOICES.items():
        if getattr(config, name) not in known:
            raise ValueError(f"method {config.name!r}: {name} = {getattr(config, name)!r} is not one of {list(known)}")
    if config.wind.form not in WIND_FORMS:
        raise ValueError(f"method {config.name!r}: wind.form = {config.wind.form!r} is not one of {list(WIND_FORMS)}")
    if len(config.wave_drift_glr_ratios) not in (0, 2) or len(config.wave_drift_axes) != 3:
        raise ValueError(f"method {config.name!r}: wave_drift_glr_ratios takes two ratios (fast, slow) or none, "
                         "wave_drift_axes three flags (surge, sway, yaw)")


def method_from_parameters(params: dict) -> MethodConfig:
    """The method a summary's `parameters` record (every field, as written by the summary), checked."""
    def fields(d: dict) -> dict:  # JSON gives lists where the dataclasses hold tuples
        return {k: tuple(v) if isinstance(v, list) else v for k, v in d.items() if k != "wind"}

    config = MethodConfig(**fields(params), wind=WindFitConfig(**fields(params.get("wind", {}))))
    check_config(config)
    return config
