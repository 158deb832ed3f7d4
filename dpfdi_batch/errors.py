"""Error types, one per layer; each message names the file and the problem."""


class DpfdiError(Exception):
    """Base of every error the tool reports to a user as one line."""


class VesselFileError(DpfdiError):
    """The vessel file is missing a key, has a wrong type or describes an impossible vessel."""


class PipelineFileError(DpfdiError):
    """A pipeline or scenario definition is invalid."""


class LogReadError(DpfdiError):
    """An MCAP log cannot be read, or lacks what analysis needs."""


class AnalysisError(DpfdiError):
    """The log was read but cannot be analysed (too short, all gap, no calibration span)."""


class WindFitFileError(DpfdiError):
    """A saved wind fit that cannot be read."""
