"""Fault detection and isolation on one voyage, in the order it runs: calibration (wind fit, validation, bias,
thresholds), detection (windows against the threshold, episodes), isolation (which thruster, how much), then
what is derived from the episodes (thruster health, caveats, evidence, the counterfactual replay)."""

from .analysis import Analysis, Episode, analyze_voyage
from .calibration import Calibration, calibrate_voyage
from .methods import DEFAULT, METHODS, PAPER, MethodConfig

__all__ = ["DEFAULT", "METHODS", "PAPER", "Analysis", "Calibration", "Episode", "MethodConfig", "analyze_voyage",
           "calibrate_voyage"]
