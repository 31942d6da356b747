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

# the names dockctl's top level gives (its __all__, the one list of them), re-exported
from dockctl.api.campaigns import Campaign as Campaign
from dockctl.api.campaigns import campaigns as campaigns
from dockctl.api.campaigns import examples as examples
from dockctl.api.campaigns import load as load
from dockctl.api.comparing import compare as compare
from dockctl.api.results import Channel as Channel
from dockctl.api.results import Log as Log
from dockctl.api.results import RunResult as RunResult
from dockctl.api.results import open as open
from dockctl.api.running import NothingToRunError as NothingToRunError
from dockctl.api.running import RunStoppedError as RunStoppedError
from dockctl.api.running import execute as execute
from dockctl.api.running import run as run
from dockctl.errors import DockctlError as DockctlError
from dockctl.errors import ScenarioError as ScenarioError
