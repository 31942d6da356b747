"""A law whose demand turns NaN after 1 s: the controller's error, not the vehicle diverging
(issue 45, item 7)."""

from dockctl.controller import PythonController


class Hooks(PythonController):
    def step1(self, obs, params, nominal, state):
        return (float("nan") if obs[0] > 1.0 else 0.0, 0.0, 0.0, 0.0)
