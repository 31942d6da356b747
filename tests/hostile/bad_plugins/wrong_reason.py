"""An abort rule that answers a reason of no interface's (7): the case's error."""

from dockctl.controller import PythonController


class Hooks(PythonController):
    def abort(self, obs, params, nominal, state):
        return 7  # no reason of the interface's (0 to 4)
