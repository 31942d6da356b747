"""A Ctrl-C that arrives while its law runs, once (DOCKCTL_TEST_CTRL_C names a flag file): an
interruption, not the case's error (issue 45, item 6)."""

import os

from dockctl.controller import PythonController


class Hooks(PythonController):  # a Ctrl-C that arrives while its law runs, once
    def step1(self, obs, params, nominal, state):
        flag = os.environ.get("DOCKCTL_TEST_CTRL_C", "")
        if obs[0] > 1.0 and flag and os.path.exists(flag):
            os.remove(flag)
            raise KeyboardInterrupt
        return (0.0, 0.0, 0.0, 0.0)
