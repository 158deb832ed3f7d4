"""dpfdi-batch: model-based thruster failure detection and isolation for DP vessels, on MCAP logs."""

__version__ = "0.1.0"
