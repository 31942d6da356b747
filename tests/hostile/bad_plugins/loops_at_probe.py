"""A switch rule that never returns, from the first call (the probe's): the probe is stopped
at its deadline, and the plugin refused (issue 45, item 9)."""

from dockctl.controller import PythonController


class Hooks(PythonController):
    def switch(self, obs, params, nominal, state):
        while True:
            pass
