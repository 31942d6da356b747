"""What a controller plugin's author imports (docs/controllers.md): the declaration, the
hooks' signatures and arrays, and the two ways to write the hooks.

    from dockctl.controller import Controller             # the declaration: light to import
    from dockctl.controller import LAW, RULE, Hooks, views  # compiled hooks (numba cfuncs)
    from dockctl.controller import PythonController         # or plain Python

A package declares `Controller(name, hooks="pkg.laws:HOOKS", params=Params, state_size=n)`
under the entry-point group `dockctl.controllers`. Its module is read wherever a campaign is
validated, so it should import nothing heavier than this declaration: the hooks' module, and
numba, are imported only where its cases run.
"""

from __future__ import annotations

import importlib
from typing import Any

from dockctl.campaign.controllers import GROUP, Controller

_FROM = {
    **dict.fromkeys(
        ("LAW", "RULE", "OBS", "NOMINAL", "TAU", "views", "rule_views", "Hooks"), "core.hooks"
    ),
    **dict.fromkeys(("MAX_PARAMS", "MAX_STATE", "N_NOMINAL", "N_OBS"), "core.layout"),
    "PythonController": "plugins",
}
__all__ = ["GROUP", "Controller", "index", *_FROM]


def __getattr__(name: str) -> Any:
    if name in _FROM:  # the core's parts, imported where a controller's hooks are
        return getattr(importlib.import_module(f"dockctl.sim.{_FROM[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def index(name: str) -> int:
    """The position of an observation (OBS) or a nominal value (NOMINAL) in its array."""
    from dockctl.sim.core.hooks import NOMINAL, OBS

    for table in (OBS, NOMINAL):
        for i, (n, _, _) in enumerate(table):
            if n == name:
                return i
    raise KeyError(f"no observation or nominal value {name!r}")
