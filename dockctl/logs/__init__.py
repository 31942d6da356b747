"""logs: one MCAP file per case, ready for Foxglove, and reading it back.

Owns the file format (mcap: records, chunks, CRCs, verification), the ROS 2 messages (cdr),
the channels and their units (channels), the 3D scene (scene), a case's log (write: CaseLog)
and reading a log (read: inspect, read_series). May import campaign and sim (the scenario, a
case's result and row); nothing of report, run or cli.
"""

from dockctl.logs.channels import CUSTOM, EPOCH_NS, FOXGLOVE, cdr_dtype, custom_msgdef
from dockctl.logs.read import inspect, read_series
from dockctl.logs.scene import MAX_TRAIL_POINTS, thinned
from dockctl.logs.write import ATTACHMENT, LOG_BYTES_PER_SAMPLE, CaseLog, LoggedCase

__all__ = [
    "ATTACHMENT",
    "CUSTOM",
    "EPOCH_NS",
    "FOXGLOVE",
    "LOG_BYTES_PER_SAMPLE",
    "MAX_TRAIL_POINTS",
    "CaseLog",
    "LoggedCase",
    "cdr_dtype",
    "custom_msgdef",
    "inspect",
    "read_series",
    "thinned",
]
