"""MCAP input and output: reading logs into frames, writing JSON-encoded MCAP files."""

from .decoders import DECODERS
from .reader import RawLog, TopicData, read_log
from .writer import Attachment, McapContent, TopicSeries, write_mcap

__all__ = ["DECODERS", "Attachment", "McapContent", "RawLog", "TopicData", "TopicSeries", "read_log", "write_mcap"]
