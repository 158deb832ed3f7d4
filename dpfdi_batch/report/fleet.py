"""The fleet figure: each thruster group's effectiveness against the vessel's baseline, voyage by voyage, with
the trend test's line (fleet/health.py). Draws only; the numbers come from the history and the trends."""

from __future__ import annotations

from datetime import UTC, datetime

import numpy as np

from .figures import png_bytes, pyplot


def _dates(ns) -> list[datetime]:
    return [datetime.fromtimestamp(int(t) / 1e9, UTC) for t in ns]


def health_history_figure(history, trends, vessel: str) -> bytes:
    """PNG: one panel per group of `vessel`, effectiveness +- 1 stderr per voyage, Sen's line over the voyages
    tested (red where flagged), 1 = the baseline voyage."""
    plt = pyplot()
    hv = history.filter(history["vessel"] == vessel).sort("log_start_ns")
    groups = list(dict.fromkeys(hv["group"].to_list()))
    by_group = {t.group: t for t in trends if t.vessel == vessel}
    fig, axes = plt.subplots(len(groups), 1, figsize=(9, 2.4 * len(groups) + 0.6), sharex=True, squeeze=False)
    for ax, group in zip(axes[:, 0], groups, strict=True):
        hg = hv.filter(hv["group"] == group)
        eff = hg["effectiveness"].to_numpy().astype(float)
        se = np.nan_to_num(hg["stderr"].to_numpy().astype(float))
        when = _dates(hg["log_start_ns"])
        ax.errorbar(when, eff, yerr=se, fmt="o", ms=4, color="#1f77b4", ecolor="#9ecae1",
                    label="voyage estimate +- 1 stderr")
        ax.axhline(1.0, color="grey", lw=0.8, ls=":", label="baseline voyage")
        t = by_group.get(group)
        title = f"{group} ({hg['thrusters'][-1]})"
        if t is not None and t.slope is not None:
            tested = hg.filter((hg["log_start_ns"] >= t.first_start_ns) & (hg["log_start_ns"] <= t.last_start_ns)
                               & hg["effectiveness"].is_not_null())
            x = np.arange(tested.height)
            colour = "#d62728" if t.flagged else "#555555"
            ax.plot(_dates(tested["log_start_ns"]), t.intercept + t.slope * x, color=colour, lw=1.5, ls="--",
                    label=f"Sen's slope: {-t.decline:+.0%} over {t.voyages} voyages, p = {t.p_value:.3g}")
            title += ": FLAGGED, getting worse" if t.flagged else ": no significant decline"
        elif t is not None:
            title += f": not tested ({t.note})"
        ax.set_title(title, fontsize=10, color="#d62728" if t is not None and t.flagged else "black")
        ax.set_ylabel("effectiveness [-]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="lower left")
    axes[-1, 0].set_xlabel("voyage start (UTC)")
    fig.suptitle(f"{vessel}: thruster health against the baseline, by voyage", fontsize=11)
    fig.autofmt_xdate()
    return png_bytes(fig)
