"""Case-steps per second of the simulation core on one core (whole missions, camera in the loop).

One case-step is one control step of one case: plant (RK4), controllers and camera. The core is
loaded (or compiled) before timing. N = 18 is the main job's size. The last line printed is a
JSON object with the figures.
"""

from __future__ import annotations

import json
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from dockctl.campaign.scenario import Scenario  # noqa: E402
from dockctl.sim.mission import simulate, warm  # noqa: E402


def missions(n: int, seed: int = 0) -> list[Scenario]:
    """n whole missions over a spread of currents and start offsets."""
    rng = np.random.default_rng(seed)
    return [
        Scenario(
            current={
                "speed": float(rng.uniform(0, 0.4)),
                "direction_deg": float(rng.uniform(-180, 180)),
            },
            start={"x": float(rng.uniform(-10, -6)), "y": float(rng.uniform(-2, 2))},
            time_limit_s=120,
        )
        for _ in range(n)
    ]


def case_steps_per_s(n: int) -> tuple[float, float]:
    scenarios = missions(n)
    t0 = time.perf_counter()
    results = simulate(scenarios)
    wall = time.perf_counter() - t0
    steps = sum(round(r.end_time_s / s.dt) for r, s in zip(results, scenarios, strict=True))
    return steps / wall, wall


def main() -> None:
    sizes = [int(a) for a in sys.argv[1:]] or [1, 18, 100, 1000]
    warm()
    figures = {}
    for n in sizes:
        rate, wall = case_steps_per_s(n)
        us = 1e6 / rate
        print(f"N={n:5d}: {rate:12,.0f} case-steps/s ({us:6.2f} us per case-step, {wall:.1f} s)")
        figures[f"case_steps_per_s_n{n}"] = round(rate)
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
