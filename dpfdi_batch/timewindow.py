"""A time window of a voyage (`analyze --from T --to T`): what is analysed, and the log kept around it to
calibrate on. Times are seconds since the log's first message, or UTC times."""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass, replace

from .errors import DpfdiError
from .ingest.voyage import Voyage


@dataclass(frozen=True)
class TimeWindow:
    """Seconds since the log's start: the window detection looks at, and the span calibrated on around it."""

    from_s: float
    to_s: float
    calibrated_from_s: float
    calibrated_to_s: float

    def record(self) -> dict:
        """For the summary."""
        return {"from_s": round(self.from_s, 3), "to_s": round(self.to_s, 3),
                "calibrated_on_s": [round(self.calibrated_from_s, 3), round(self.calibrated_to_s, 3)],
                "calibration": "the log around the window: wind fit, bias and threshold from that span, failures "
                               "found anywhere in it left out of them as for a whole log; only the episodes that "
                               "overlap the window are reported"}


def parse_time(text: str, start_ns: int, what: str) -> float:
    """Seconds since the log's start from '1520', '1520.5' or a UTC time ('2026-12-14T03:12:00Z'; a time with
    no zone is taken as UTC)."""
    try:
        return float(text)
    except ValueError:
        pass
    try:
        t = dt.datetime.fromisoformat(text.strip().replace("Z", "+00:00"))
    except ValueError:
        raise DpfdiError(f"{what} {text!r} is neither seconds from the log start nor a UTC time like "
                         "2026-12-14T03:12:00Z") from None
    if t.tzinfo is None:
        t = t.replace(tzinfo=dt.UTC)
    return t.timestamp() - start_ns / 1e9


def utc_text(start_ns: int, t_s: float | None) -> str:
    """A time of the log as a reader's UTC ('2026-12-14 03:12:00 UTC'; None: the end of the log)."""
    if t_s is None:
        return "end of log"
    return dt.datetime.fromtimestamp(start_ns / 1e9 + t_s, tz=dt.UTC).strftime("%Y-%m-%d %H:%M:%S UTC")


def _utc(start_ns: int, t_s: float) -> str:
    return dt.datetime.fromtimestamp(start_ns / 1e9 + t_s, dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def _why_empty(lo: float, hi: float, end: float) -> str:
    """Which end of the window is wrong, in the log's seconds."""
    if lo >= end:
        return f"the window starts ({lo:.1f} s) after the log ends"
    if hi <= 0.0:
        return f"the window ends ({hi:.1f} s) before the log starts"
    return f"--from ({lo:.1f} s) is not before --to ({hi:.1f} s): the window is empty"


def restrict(voyage: Voyage, from_text: str | None, to_text: str | None, margin_s: float,
             min_span_s: float) -> tuple[Voyage, TimeWindow]:
    """The voyage cut to the window plus `margin_s` on each side (at least `min_span_s` in all, which the
    calibration needs), and the window; a window outside the log or empty is an error naming the log."""
    t = voyage.t_s
    end = float(t[-1])
    lo = 0.0 if from_text is None else parse_time(from_text, voyage.start_ns, "--from")
    hi = end if to_text is None else parse_time(to_text, voyage.start_ns, "--to")
    if not (lo < hi) or hi <= 0.0 or lo >= end:
        raise DpfdiError(f"{voyage.path}: {_why_empty(lo, hi, end)}; the log runs 0 to {end:.1f} s since its start, "
                         f"{_utc(voyage.start_ns, 0.0)} to {_utc(voyage.start_ns, end)}")
    lo, hi = max(lo, 0.0), min(hi, end)
    grow = max(margin_s, 0.5 * (min_span_s - (hi - lo)))
    c_lo, c_hi = max(0.0, lo - grow), min(end, hi + grow)
    keep = (t >= c_lo) & (t <= c_hi)
    first = int(keep.argmax())
    cut = replace(voyage, frame=voyage.frame.slice(first, int(keep.sum())))
    return cut, TimeWindow(lo, hi, float(cut.t_s[0]), float(cut.t_s[-1]))
