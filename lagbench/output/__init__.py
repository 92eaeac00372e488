"""What a run leaves on disk: summary, time series, ParaView snapshots and figures.

See :mod:`lagbench.output.folder` for the layout of a run folder.
"""

from .folder import OutputExistsError, RunFolder
from .snapshots import Snapshot
from .summary import build_summary, json_safe
from .timeseries import records_to_frame

__all__ = [
    "OutputExistsError",
    "RunFolder",
    "Snapshot",
    "build_summary",
    "json_safe",
    "records_to_frame",
]
