"""los_pid_py: the laws of dockctl_los_pid.laws run as plain Python (for prototyping: the
same numbers as the compiled controller, at Python's speed)."""

from __future__ import annotations

from dockctl.controller import PythonController
from dockctl_los_pid import laws


class LosPid(PythonController):
    def step1(self, obs, params, nominal, state):
        tau = [0.0, 0.0, 0.0, 0.0]
        laws.step1(obs, params, nominal, state, tau)
        return tau

    def step2(self, obs, params, nominal, state):
        tau = [0.0, 0.0, 0.0, 0.0]
        laws.step2(obs, params, nominal, state, tau)
        return tau

    def switch(self, obs, params, nominal, state):
        return laws.switch(obs, params, nominal, state) == 1

    def abort(self, obs, params, nominal, state):
        return laws.abort(obs, params, nominal, state) == 1
