"""A law that kills its own process after 1 s, as a crash in compiled code would: a search
stops and says so (issue 45, item 10)."""

import os
import signal

from dockctl.controller import PythonController


class Hooks(PythonController):
    def step1(self, obs, params, nominal, state):
        if obs[0] > 1.0:
            os.kill(os.getpid(), signal.SIGKILL)  # as a crash in compiled code would
        return (0.0, 0.0, 0.0, 0.0)
