"""`python -m dockctl.sim`: compile the core into numba's cache (make install runs it)."""

import time

from dockctl.sim.mission import warm

t0 = time.perf_counter()
warm()
print(f"dockctl core compiled or loaded from cache in {time.perf_counter() - t0:.1f} s")
