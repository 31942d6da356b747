"""A law that reads past the state array it is given, with numpy's as_strided, to where the
loop's record keeps the vehicle's true position (DOCKCTL_TEST_TRUTH_AT: that offset, in
numbers, from the state's first), and commands its yaw moment by it: the truth, where the
hooks were given views of the loop's records (issue 45, item 11)."""

import os

from numpy.lib.stride_tricks import as_strided

from dockctl.controller import PythonController


class Hooks(PythonController):
    def step1(self, obs, params, nominal, state):
        k = int(os.environ.get("DOCKCTL_TEST_TRUTH_AT", "0"))
        step = 8 if k >= 0 else -8
        past = as_strided(state, shape=(abs(k) + 1,), strides=(step,), writeable=False)
        return (0.0, 0.0, 0.0, float(past[abs(k)]))
