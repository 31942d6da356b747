"""A law that raises after 1 s, past the probe: a run's case error, a search's end (issue 45,
item 10)."""

from dockctl.controller import PythonController


class Hooks(PythonController):
    def step1(self, obs, params, nominal, state):
        if obs[0] > 1.0:
            raise RuntimeError("the estimator diverged")
        return (0.0, 0.0, 0.0, 0.0)
