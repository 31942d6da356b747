"""Imports the core's records, where the truth is: refused before any case runs (conformance
check 3)."""

from dockctl.controller import PythonController
from dockctl.sim import mission  # noqa: F401 - the core's records: what a controller is not given


class Hooks(PythonController):
    pass
