"""Fleet nights: a batch over many logs (one bad log never stops it), which vessel file each log belongs to,
and each vessel's thruster health across voyages."""

from .batch import BatchItem, find_logs, run_batch
from .health import TrendRule, trends
from .vessels import vessel_for

__all__ = ["BatchItem", "TrendRule", "find_logs", "run_batch", "trends", "vessel_for"]
