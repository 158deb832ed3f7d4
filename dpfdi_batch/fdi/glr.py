"""A sequential test for a thruster's loss on the equation error: a generalised likelihood ratio (GLR) per thruster.

The equation error e (the body force the healthy model cannot explain) carries a slowly varying drift (current, wave
drift, wind-model error) and, once thruster j loses a share a of its force from sample k on, the term -a f_j(t) with
f_j its commanded force. The drift is predicted by an exponential mean of e's past (memory `memory_s`); the
innovations nu = e - that prediction are then tested, for every thruster and every onset k within `horizon_s` of
now, against the innovations a loss from k would leave (rho, known in closed form for an exponential mean), with a
chosen in [0, max_loss]. A loss that the DP controller answers by asking ever more of the dead thruster gathers
evidence as its command grows; a drift whose course has no likeness to a thruster's command gathers little.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..model.signals import exponential_mean

MAX_LOSS = 1.2  # the largest share of its command a thruster is taken to lose (its rating may be off by some %)


@dataclass(frozen=True)
class LossEvidence:
    """Per sample: the largest GLR statistic of a loss (any thruster, any onset within the horizon), the thruster
    and the onset sample it was found for."""

    statistic: np.ndarray  # (n,)
    thruster: np.ndarray  # (n,) index, -1 where no loss is evident at all
    onset: np.ndarray  # (n,) sample index of the onset that statistic was found for
    onsets: np.ndarray  # (K,) the onsets searched (sample index, on the test's grid)
    energy: np.ndarray  # (N, K) sum rho W rho over the whole horizon after each onset, per thruster: the statistic
    # a total loss there would reach without noise (a loss of share a reaches a^2 times it)
    horizon: int  # samples of the horizon

    def detectable_share(self, limit: float, usable: np.ndarray) -> np.ndarray:
        """Per thruster (N,): the median over usable onsets with a whole horizon in the log of the share of its
        command whose loss, without noise, takes the statistic to `limit` within the horizon, clipped to [0, 1]
        (1: not even a total loss). The test's counterpart of the windows' detectable loss (health.py)."""
        n = len(self.statistic)
        inside = (self.onsets + self.horizon <= n) & usable[self.onsets]
        if not inside.any() or not np.isfinite(limit):
            return np.ones(len(self.energy))
        with np.errstate(divide="ignore"):
            share = np.sqrt(limit / np.maximum(self.energy[:, inside], 1e-300))
        return np.clip(np.median(share, axis=1), 0.0, 1.0)

    def crossings(self, limit: float) -> np.ndarray:
        """Samples where the statistic rises above `limit` (was at or below it on the sample before)."""
        over = self.statistic > limit
        return np.flatnonzero(over & ~np.concatenate([[False], over[:-1]]))


def _filled(x: np.ndarray, usable: np.ndarray) -> np.ndarray:
    """x with each unusable sample holding the last usable value before it (the first usable one at the start)."""
    if usable.all():
        return x
    if not usable.any():
        return np.zeros_like(x)
    idx = np.where(usable, np.arange(len(x)), 0)
    np.maximum.accumulate(idx, out=idx)
    idx[: int(np.argmax(usable))] = int(np.argmax(usable))
    return x[idx]


def prediction(x: np.ndarray, factor: float) -> np.ndarray:
    """One-step prediction of x (n, 3) from its past: p_t = c p_{t-1} + (1 - c) x_{t-1}, c = `factor`, started at
    the mean of the first memory's worth of samples (not the first sample, which may be far from it)."""
    m = max(1, min(len(x), int(round(1.0 / max(1.0 - factor, 1e-9)))))
    x0 = x[:m].mean(axis=0, keepdims=True)
    y = exponential_mean(x, factor, x0)  # y_t = c y_{t-1} + (1 - c) x_t
    return np.concatenate([x0, y[:-1]])


def innovations(x: np.ndarray, usable: np.ndarray, factor: float) -> tuple[np.ndarray, np.ndarray]:
    """x (n, 3), filled over its unusable samples, less its one-step `prediction` (zero where unusable), and that
    prediction: what the test sees of a signal once the drift estimate has taken its slow part."""
    filled = _filled(np.nan_to_num(x), usable)  # a new array: made the innovations in place
    p = prediction(filled, factor)
    np.subtract(filled, p, out=filled)
    filled[~usable] = 0.0
    return filled, p


def loss_evidence(err: np.ndarray, forces: Sequence[np.ndarray], usable: np.ndarray, dt: float, memory_s: float,
                  horizon_s: float, grid_s: float, max_loss: float = MAX_LOSS) -> LossEvidence:
    """The GLR statistic of a loss per sample, from the equation error `err` (n, 3) and each thruster's commanded
    body force `forces[j]` (n, 3): an (N, n, 3) array, or a sequence that makes each when asked
    (`windows.ThrusterForces`: a long log's forces are never all held). Unusable samples add no evidence. Each axis
    is weighted by the inverse robust variance of its innovations, so the statistic is in units of a white-noise
    chi-square (the innovations are not white: its scale is set per voyage from its own median, see `loss_limit`).
    Onsets lie on a `grid_s` grid; the loop runs over the offsets into the horizon, each step vectorised over every
    thruster, every onset of the log and the axes."""
    n = len(err)
    c = float(np.exp(-dt / memory_s))
    nu = innovations(err, usable, c)[0]
    spread = 1.4826 * np.median(np.abs(nu[usable] - np.median(nu[usable], axis=0)), axis=0) if usable.any() else 1.0
    w = 1.0 / np.maximum(spread, 1e-9) ** 2
    grid = max(1, int(round(grid_s / dt)))
    H = max(1, int(round(horizon_s / dt)))
    ks = np.arange(0, n, grid)
    K = len(ks)
    if not len(forces):
        return LossEvidence(np.zeros(n), np.full(n, -1), np.zeros(n, dtype=int), ks, np.zeros((0, K)), H)
    nf = np.empty((len(forces), grid, K, 3))  # each thruster's innovations by offset, made one thruster at a time
    carry = np.empty((len(forces), K, 3))  # c^h p_f(k): what the exponential mean had learnt of f before k
    for j in range(len(forces)):
        innovation, predicted = innovations(forces[j], usable, c)
        _by_offset(innovation, grid, out=nf[j])
        carry[j] = predicted[ks]
    wnu = _by_offset(nu * w, grid)
    use = _by_offset(np.repeat(usable[:, None].astype(float), 3, axis=1), grid)  # per axis: no broadcast per step
    best, thruster, onset, y = _scan_horizon(nf, carry, wnu, use, w, ks, min(H, n), c, max_loss)
    back = lambda a: a.T.reshape(-1)[:n]  # noqa: E731  (from [r, row] to sample row grid + r)
    return LossEvidence(back(best), back(thruster), back(onset), ks, y, H)


def _scan_horizon(nf: np.ndarray, carry: np.ndarray, wnu: np.ndarray, use: np.ndarray, w: np.ndarray, ks: np.ndarray,
                  H: int, c: float, max_loss: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """For each sample (by offset, [r, i]), the largest statistic over every thruster and every onset on the grid
    up to `H` samples before it, its thruster and onset, and each onset's sum rho . W rho over the horizon: one loop
    over the offsets into the horizon, each step over every thruster and onset at once, in buffers made once
    (`carry` is scaled in place)."""
    N, grid, K = nf.shape[0], nf.shape[1], nf.shape[2]
    x = np.zeros((N, K))  # -sum rho . W nu, so that a loss is positive
    y = np.zeros((N, K))  # sum rho . W rho
    best, thruster, onset = np.zeros((grid, K)), np.full((grid, K), -1), np.zeros((grid, K), dtype=int)
    rho_buf, sq_buf, dot_buf, a_buf, t_buf = (np.empty(N * K * 3), np.empty(N * K * 3), np.empty(N * K),
                                              np.empty(N * K), np.empty(N * K))
    for h in range(H):  # every thruster and onset at once
        q, r = divmod(h, grid)  # sample k + h of onset k = i grid lies at [r, i + q] of the arrays by offset
        m = K - q
        rho, sq = (buf[: N * m * 3].reshape(N, m, 3) for buf in (rho_buf, sq_buf))  # contiguous, as new arrays
        dot, a, t = (buf[: N * m].reshape(N, m) for buf in (dot_buf, a_buf, t_buf))
        np.multiply(carry[:, :m], use[r, q:], out=rho)
        np.add(nf[:, r, q:], rho, out=rho)
        xm, ym = x[:, :m], y[:, :m]
        xm -= np.einsum("tij,ij->ti", rho, wnu[r, q:], out=dot)
        np.multiply(rho, rho, out=sq)
        ym += np.matmul(sq, w, out=dot)
        np.maximum(ym, 1e-300, out=a)
        np.divide(xm, a, out=a)
        np.clip(a, 0.0, max_loss, out=a)
        np.multiply(2.0, a, out=t)  # stat = 2 a x - a a y, in this order
        t *= xm
        np.multiply(a, a, out=a)
        a *= ym
        t -= a
        top_stat = t.max(axis=0)
        b = best[r, q:]  # a view: writing it writes best
        better = np.flatnonzero(top_stat > b)
        if len(better):  # the first thruster of the largest: the order the loop over them had
            b[better] = top_stat[better]
            thruster[r, q + better] = np.argmax(t[:, better], axis=0)
            onset[r, q + better] = ks[better]
        carry[:, :m] *= c
    return best, thruster, onset, y


def _by_offset(a: np.ndarray, grid: int, out: np.ndarray | None = None) -> np.ndarray:
    """(..., n, d) as (..., grid, K, d), sample i grid + r at [r, i], zero past n: each offset into a `grid`-sample
    step contiguous, so that the samples k + h of every onset k on the grid are one slice. Written into `out` where
    given (no padded copy of a long log's array)."""
    n, d = a.shape[-2], a.shape[-1]
    K = -(-n // grid)
    if out is None:
        out = np.empty((*a.shape[:-2], grid, K, d))
    by_step = np.swapaxes(out, -2, -3)  # (..., K, grid, d), a view of `out`
    whole = n // grid
    by_step[..., :whole, :, :] = a[..., : whole * grid, :].reshape(*a.shape[:-2], whole, grid, d)
    if whole < K:  # the last step, part of it past the log
        rest = n - whole * grid
        by_step[..., whole, :rest, :] = a[..., whole * grid:, :]
        by_step[..., whole, rest:, :] = 0.0
    return out


def loss_limit(evidence: LossEvidence, usable: np.ndarray, ratio: float) -> float:
    """The statistic that raises an alarm: `ratio` times its median over the usable samples: robust to the failures
    in a log while they cover less than half of it (a lasting loss keeps the statistic up as the commands move)."""
    s = evidence.statistic[usable]
    return float(ratio * np.median(s)) if len(s) else np.inf
