"""A law that raises (ZeroDivisionError): the case's error, with the exception."""

from dockctl.controller import PythonController


class Hooks(PythonController):
    def step1(self, obs, params, nominal, state):
        return 1.0 / 0.0
