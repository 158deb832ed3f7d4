"""Counterfactual replay of an episode (the position-space view of the paper's Fig. 6): from the estimated onset
on, the model run without re-initialising, driven by the logged commands and wind, for the healthy vessel and for
each candidate failure, beside the measured track and heading."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.residual import RESIDUALS
from ..model.windows import predict

REPLAY_S = 300.0  # longest replay after the onset
CANDIDATES = 3  # candidate failures replayed beside the healthy vessel, most probable first...
MIN_PROBABILITY = 0.01  # ...of those at least this probable (the most probable always)


@dataclass(frozen=True)
class Replay:
    """One episode's replay over H samples for M modes (the first the healthy vessel)."""

    episode: int  # 1-based, as in the report
    t_s: np.ndarray  # (H,)
    measured: np.ndarray  # (H, 3) x_m (north), y_m (east), psi_rad
    labels: tuple[str, ...]  # (M,)
    thrusters: tuple[str | None, ...]  # (M,) the failed thruster of each mode, None for the healthy vessel
    effectiveness: np.ndarray  # (M, N) share of command each thruster delivers in the mode
    predicted: np.ndarray  # (M, H, 3)
    residual: np.ndarray  # (M, H) residual against the measurement (the method's residual, m)
    probability: np.ndarray  # (M,) the isolation's probability of the mode's thruster (nan for healthy)
    level: np.ndarray  # (M,) share of its command the mode's failed thruster delivers (nan for healthy)

    @property
    def residual_index(self) -> np.ndarray:
        """(M,) mean residual over the replay, m: the lower, the better the mode explains what happened."""
        return self.residual.mean(axis=1)


def replay(analysis, k: int, horizon_s: float = REPLAY_S, candidates: int = CANDIDATES) -> Replay:
    """Replay of episode k (0-based) from its onset (its detection less a window where no onset was estimated),
    for at most `horizon_s` or to the end of the episode, the bias frozen as detection froze it."""
    ep = analysis.episodes[k]
    voyage, iso, v = analysis.voyage, ep.isolation, analysis.verdicts
    t = voyage.t_s
    names = voyage.vessel.names
    start = ep.onset_s if ep.onset_s is not None else max(float(t[0]), ep.detected_at_s - analysis.method.window_s)
    s0 = int(np.searchsorted(t, start))
    stop = ep.ended_at_s if ep.ended_at_s is not None else float(t[-1])
    stop = min(stop, start + horizon_s)
    H = max(2, int(np.searchsorted(t, stop, side="right")) - s0)
    base = np.ones(len(names)) if iso.base is None else np.asarray(iso.base, dtype=float)
    ranked = [int(i) for i in np.argsort(-iso.probabilities)[:candidates]]
    order = [i for i in ranked if iso.probabilities[i] >= MIN_PROBABILITY] or ranked[:1]
    modes, labels, who = [base], ["healthy vessel"], [None]
    for i in order:
        m = base.copy()
        m[i] = iso.effectiveness[i] if np.isfinite(iso.effectiveness[i]) else 0.0
        modes.append(m)
        labels.append(f"{names[i]} at {m[i]:.0%} of command")
        who.append(names[i])
    E = np.vstack(modes)
    bias = None if not analysis.method.bias else v.bias[ep.span.first][None]
    pred = predict(analysis.model, analysis.drive, np.array([s0]), H, E, bias)[0]  # (M, H, 3)
    meas = analysis.drive.meas[s0: s0 + H]
    r = RESIDUALS[analysis.method.residual](pred, meas[None], voyage.vessel.length_pp_m)
    prob = np.array([np.nan, *(float(iso.probabilities[i]) for i in order)])
    level = np.array([np.nan, *(float(E[1 + j, i]) for j, i in enumerate(order))])
    return Replay(k + 1, t[s0: s0 + H], meas, tuple(labels), tuple(who), E, pred, r, prob, level)


def replays(analysis, horizon_s: float = REPLAY_S) -> list[Replay]:
    """Every episode's replay."""
    return [replay(analysis, k, horizon_s) for k in range(len(analysis.episodes))]
