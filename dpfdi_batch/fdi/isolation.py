"""Isolation: which thruster, and how much thrust it still delivers (paper eq. 8-9 and a posterior).

`paper_isolation`: each single-thruster total-loss mode simulated from the measured state at t_d over the
horizon; s_i = mean residual, P_i = 1 - s_i / sum(s), reported divided by N - 1 so that they sum to 1.

`posterior_isolation`: each thruster at each effectiveness of a grid, over several windows of the
episode (each re-initialised from the measured state, so disturbances do not accumulate). The misfit of
the best effectiveness of each thruster becomes a likelihood, with the fault-free misfit per window as its
scale; the probabilities are the normalised likelihoods under a uniform prior over thrusters.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.dynamics import Model
from ..model.windows import Drive, mode_residuals
from .methods import MethodConfig


@dataclass(frozen=True)
class Isolation:
    """Per-thruster results of one episode; `effectiveness` is per thruster (nan where not estimated)."""

    probabilities: np.ndarray  # (N,) sums to 1
    score: np.ndarray  # (N,) s_i (paper) or mean squared misfit at the best effectiveness (posterior)
    effectiveness: np.ndarray  # (N,)
    healthy_score: float
    mode_residuals: np.ndarray  # (N, S) residual of each thruster's best mode, mean over the isolation windows
    t_offsets_s: np.ndarray  # (S,)
    base: np.ndarray | None = None  # effectiveness of an earlier, still lasting failure the modes started from

    def reference(self) -> np.ndarray:
        """(N,) the effectiveness the modes started from: all 1, or an earlier failure's that still lasts."""
        return np.ones(len(self.probabilities)) if self.base is None else self.base.copy()

    def failure(self) -> np.ndarray:
        """(N,) the reference with the most probable thruster at its estimated effectiveness (0, a total loss, where
        none was estimated): the failure this isolation names, as a mode."""
        k = int(np.argmax(self.probabilities))
        out = self.reference()
        out[k] = self.effectiveness[k] if np.isfinite(self.effectiveness[k]) else 0.0
        return out

    @property
    def explained(self) -> float:
        """Share of the healthy model's misfit that the best failure mode removes (0: none, 1: all)."""
        return 1.0 - float(self.score.min()) / max(self.healthy_score, 1e-12)


def paper_isolation(model: Model, drive: Drive, t_d: int, horizon: int, config: MethodConfig,
                    length_m: float) -> Isolation:
    """Paper eq. 8-9 from sample t_d over `horizon` samples."""
    n_thr = drive.thrust.shape[1]
    modes = total_loss_modes(n_thr)
    r = mode_residuals(model, drive, np.array([t_d]), horizon, modes, None, config.residual, length_m)[1][0]  # (M, S)
    s = r[1:].mean(axis=1)
    P = 1.0 - s / s.sum()
    return Isolation(P / max(n_thr - 1, 1), s, np.full(n_thr, np.nan), float(r[0].mean()), r[1:],
                     np.arange(horizon) * drive.dt)


def posterior_isolation(model: Model, drive: Drive, starts: np.ndarray, length: int, config: MethodConfig,
                        length_m: float, bias: np.ndarray | None, misfit0: float,
                        base: np.ndarray | None = None, segments: np.ndarray | None = None) -> Isolation:
    """Grid over (thruster, effectiveness) on the given windows; `misfit0` is the fault-free mean squared
    residual per window, the likelihood's noise scale. `base` (N,) is the effectiveness already known (an
    earlier failure that still lasts): every mode, the reference one included, starts from it. `bias` is (B, 3),
    or (B, M, 3) one per mode of `posterior_modes`. `segments` (B,) labels windows judged alike (one bias rule):
    the likelihood's model-error share is set on each segment's own signature (one segment unless given)."""
    n_thr = drive.thrust.shape[1]
    grid = np.asarray(config.effectiveness_grid)
    E = len(grid)
    base = np.ones(n_thr) if base is None else np.asarray(base, dtype=float)
    modes = posterior_modes(base, config)
    r = mode_residuals(model, drive, starts, length, modes, bias, config.residual, length_m)[1]  # (B, M, S)
    J = (r**2).mean(axis=2)  # (B, M) misfit per window
    # Likelihood scale: fault-free misfit plus a model-error share of the failure's own signature, so that two
    # modes that differ by less than the model can resolve (a close tunnel pair) come out near even odds. Per
    # segment: where the bias learnt with each mode takes up most of a failure, its signature is small, and a
    # scale set on the mean over all windows would take the frozen-bias windows' model error for evidence.
    segments = np.zeros(len(starts), dtype=int) if segments is None else np.asarray(segments)
    scale = np.empty(len(starts))
    for seg in np.unique(segments):
        on = segments == seg
        mean = J[on].mean(axis=0)
        signature = max(float(mean[0]) - float(mean[1:].min()), 0.0)
        scale[on] = max(misfit0, 1e-9) + config.model_error**2 * signature
    per_thr = J[:, 1:].reshape(len(starts), n_thr, E).sum(axis=0)  # (N, E)
    weighed = (J[:, 1:] / scale[:, None]).reshape(len(starts), n_thr, E).sum(axis=0)  # (N, E) in units of scale
    best = weighed.argmin(axis=1)
    eff = np.array([_refine(grid, weighed[i], best[i]) for i in range(n_thr)])
    score = per_thr[np.arange(n_thr), best] / len(starts)
    evidence = weighed[np.arange(n_thr), best]
    loglik = -config.window_dof * (evidence - evidence.min()) / 2.0
    p = np.exp(loglik - loglik.max())
    p /= p.sum()
    mode_r = r[:, 1:].mean(axis=0).reshape(n_thr, E, length)[np.arange(n_thr), best]
    eff = eff * base  # of the commanded thrust, including what an earlier failure already took
    return Isolation(p, score, eff, float(J[:, 0].mean()), mode_r, np.arange(length) * drive.dt,
                     None if np.all(base == 1.0) else base)


def posterior_modes(base: np.ndarray, config: MethodConfig) -> np.ndarray:
    """(1 + N * E, N): the reference `base`, then each thruster at each effectiveness of the grid times its base."""
    return np.vstack([base, single_thruster_modes(base, np.asarray(config.effectiveness_grid))])


def total_loss_modes(n_thr: int) -> np.ndarray:
    """(1 + N, N): the healthy vessel, then each thruster dead in turn (the paper's failure modes)."""
    return np.vstack([np.ones((1, n_thr)), 1.0 - np.eye(n_thr)])


def single_thruster_modes(base: np.ndarray, levels: np.ndarray) -> np.ndarray:
    """(N * L, N) modes: thruster i at each of `levels` times its `base` effectiveness, the others at theirs;
    thruster 0's L modes first."""
    n_thr, L = len(base), len(levels)
    modes = np.tile(base, (n_thr * L, 1))
    for i in range(n_thr):
        modes[i * L: (i + 1) * L, i] = base[i] * levels
    return modes


def _refine(grid: np.ndarray, cost: np.ndarray, i: int) -> float:
    """Parabolic refinement of a grid minimum, clipped to [0, 1]."""
    if 0 < i < len(grid) - 1:
        c0, c1, c2 = cost[i - 1], cost[i], cost[i + 1]
        den = c0 - 2 * c1 + c2
        if den > 0:
            h = grid[i + 1] - grid[i]
            return float(np.clip(grid[i] + 0.5 * h * (c0 - c2) / den, 0.0, 1.0))
    return float(grid[i])


def gain_misfit(model: Model, drive: Drive, starts: np.ndarray, length: int, config: MethodConfig, length_m: float,
                bias: np.ndarray | None, base: np.ndarray | None = None) -> float:
    """Least mean squared misfit per window over every thruster delivering each multiple of `config.gain_grid` of
    its command (from `base`): the score of "a thruster gives more than the model expects"."""
    n_thr = drive.thrust.shape[1]
    base = np.ones(n_thr) if base is None else np.asarray(base, dtype=float)
    modes = single_thruster_modes(base, np.asarray(config.gain_grid))
    return float(mode_misfits(model, drive, starts, length, modes, bias, config, length_m).min())


def mode_misfits(model: Model, drive: Drive, starts: np.ndarray, length: int, modes: np.ndarray,
                 bias: np.ndarray | None, config: MethodConfig, length_m: float) -> np.ndarray:
    """Mean squared misfit per window (M,) of each mode (M, N) over the windows: the score posterior isolation
    gives a mode."""
    r = mode_residuals(model, drive, starts, length, modes, bias, config.residual, length_m)[1]
    return (r**2).mean(axis=2).mean(axis=0)
