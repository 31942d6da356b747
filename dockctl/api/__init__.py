"""dockctl's Python API: what the commands do, as keyword-only functions for scripts and
notebooks. They raise dockctl's own errors (DockctlError and its subclasses, ScenarioError for a
campaign's located problems), print nothing and never exit; the commands of dockctl.cli call
them and turn their errors into exit codes.

    >>> import dockctl
    >>> result = dockctl.run("example:smoke", output="runs/smoke", logs="all")
    >>> result.summary["aggregate"]["success_rate"]
    1.0
    >>> result.cases.to_pandas()                      # a row per case
    >>> result.log("c0000").channel("/vehicle/state")  # a log's channel as columns
"""

from dockctl.api.campaigns import Campaign, campaigns, examples, load
from dockctl.api.comparing import compare
from dockctl.api.results import Channel, Log, RunResult, open
from dockctl.api.running import NothingToRunError, RunStoppedError, execute, run
from dockctl.errors import DockctlError, ScenarioError

__all__ = [
    "Campaign",
    "Channel",
    "DockctlError",
    "Log",
    "NothingToRunError",
    "RunResult",
    "RunStoppedError",
    "ScenarioError",
    "compare",
    "examples",
    "load",
    "open",
    "run",
]
_ = (campaigns, execute)  # the commands' own entry points, outside __all__
