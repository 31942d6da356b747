"""A law that crashes its process at its first call (the probe's), as a fault in compiled
code would: the plugin refused, said, and dockctl alive (issue 45, item 9)."""

import os
import signal

from dockctl.controller import PythonController


class Hooks(PythonController):
    def step1(self, obs, params, nominal, state):
        os.kill(os.getpid(), signal.SIGSEGV)
        return (0.0, 0.0, 0.0, 0.0)
