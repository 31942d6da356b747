"""A correct law of 2 ms a step: the same cases at any -j (issue 45, item 8)."""

import time

from dockctl.controller import PythonController


class Hooks(PythonController):  # correct, but 2 ms a step: an estimator in Python
    def step1(self, obs, params, nominal, state):
        time.sleep(0.002)
        return (0.0, 0.0, 0.0, 0.0)
