"""Outputs of an analysis: the summary and its contract check, the annotated MCAP copy, figures, the HTML report
and the evidence bundle. Figures import matplotlib lazily, so the summary alone stays light."""

from .contract import summary_problems
from .summary import build_summary, summary_bytes

__all__ = ["build_summary", "summary_bytes", "summary_problems"]
