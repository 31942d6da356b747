"""A law whose demand is three numbers, not four: the case's error."""

from dockctl.controller import PythonController


class Hooks(PythonController):
    def step1(self, obs, params, nominal, state):
        return (1.0, 2.0, 3.0)
