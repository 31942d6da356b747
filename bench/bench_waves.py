"""The cost of waves (model.md sec. 2.3): case-steps per second of whole missions on one core
without waves, in a sea of 128 components evaluated at 10 Hz (the default) and at every step,
the same missions and seeds, interleaved (the figures of one run compare). The target: at most
1.5 times a case-step's time without waves. The last line printed is a JSON object.
"""

from __future__ import annotations

import json
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

from bench_core import missions  # noqa: E402

from dockctl.sim.mission import simulate, warm  # noqa: E402

SEA = {"sea_state": 3, "components": 128}


def _at_sea(s, waves: dict):
    return s.model_copy(update={"waves": s.waves.model_copy(update=waves)})


def _rate(scenarios) -> float:
    t0 = time.perf_counter()
    results = simulate(scenarios, seeds=list(range(len(scenarios))))
    wall = time.perf_counter() - t0
    return sum(round(r.end_time_s / s.dt) for r, s in zip(results, scenarios, strict=True)) / wall


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 100
    warm()
    calm = missions(n)
    kinds = {
        "none": calm,
        "waves_10hz": [_at_sea(s, SEA) for s in calm],
        "waves_every_step": [_at_sea(s, {**SEA, "update_hz": 100.0}) for s in calm],
    }
    for scenarios in kinds.values():
        simulate(scenarios[:2])  # compile each kind's paths before timing
    best = {k: 0.0 for k in kinds}
    for _ in range(3):  # interleaved, the best of three
        for k, scenarios in kinds.items():
            best[k] = max(best[k], _rate(scenarios))
    us = {k: 1e6 / r for k, r in best.items()}
    for k in kinds:
        print(f"{k:17s}: {us[k]:5.2f} us per case-step ({us[k] / us['none']:.2f} x none)")
    print(
        json.dumps(
            {
                "us_per_case_step": {k: round(v, 3) for k, v in us.items()},
                "ratio_10hz": round(us["waves_10hz"] / us["none"], 3),
                "ratio_every_step": round(us["waves_every_step"] / us["none"], 3),
            }
        )
    )


if __name__ == "__main__":
    main()
