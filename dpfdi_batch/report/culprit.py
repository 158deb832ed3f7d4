"""Who an episode names, in words: the one phrase every output uses (terminal, report, figures, batch index)."""

from __future__ import annotations

from collections.abc import Mapping

CANDIDATES_SHARE = 0.9  # an undecided episode lists its likeliest thrusters until they hold this much probability
MAX_CANDIDATES = 4


def candidates(probabilities: Mapping[str, float]) -> list[tuple[str, float]]:
    """The likeliest thrusters of an undecided episode, most likely first."""
    out, held = [], 0.0
    for name, p in sorted(probabilities.items(), key=lambda kv: -kv[1]):
        if held >= CANDIDATES_SHARE or len(out) == MAX_CANDIDATES:
            break
        out.append((name, p))
        held += p
    return out


def short_culprit(thruster: str | None, group: str | None) -> str:
    """The same for a table cell: the thruster, "bow group", or "undecided"."""
    return thruster or (f"{group} group" if group else "undecided")


def culprit(thruster: str | None, group: str | None, probabilities: Mapping[str, float]) -> str:
    """The thruster where isolation named one; else its group where the group is decided ("bow group (thruster
    undecided)"); else the candidates with their probabilities ("undecided: azi_bow 0.32, azi_aft 0.30")."""
    if thruster:
        return thruster
    if group:
        return f"{group} group (thruster undecided)"
    listed = ", ".join(f"{n} {p:.2f}" for n, p in candidates(probabilities))
    return f"undecided: {listed}" if listed else "undecided"
