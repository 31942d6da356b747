"""dockctl: batch scenario runner for HOME-I AUV planar docking.

The Python API (dockctl.api) is imported at the first use of one of its names, so that the
command, which imports this package first, sets its signals and thread limits before numpy
and the compiled core load.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

__all__ = [
    "Campaign",
    "Channel",
    "DockctlError",
    "Log",
    "NothingToRunError",
    "RunResult",
    "RunStoppedError",
    "ScenarioError",
    "__version__",
    "compare",
    "examples",
    "load",
    "open",
    "run",
]

if TYPE_CHECKING:
    from dockctl.api import (
        Campaign,
        Channel,
        DockctlError,
        Log,
        NothingToRunError,
        RunResult,
        RunStoppedError,
        ScenarioError,
        compare,
        examples,
        load,
        open,
        run,
    )


def __getattr__(name: str) -> Any:
    if name in __all__:
        from dockctl import api

        return getattr(api, name)
    raise AttributeError(f"module 'dockctl' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
