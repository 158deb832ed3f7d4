"""Ingest: MCAP logs to one resampled, SI, polars frame per voyage, for any mapped logger."""

from .pipeline import Pipeline, detect_pipeline, load_pipeline
from .voyage import Voyage, build_voyage

__all__ = ["Pipeline", "Voyage", "build_voyage", "detect_pipeline", "load_pipeline"]
