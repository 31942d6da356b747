"""The time per control step of each installed controller on the same missions, on one core:
the paper's laws, the robust variant, the example plugin compiled (los_pid) and its
plain-Python twin (los_pid_py), which must give the same outcomes. A controller's hooks are
loaded (or compiled) before timing. The last line printed is a JSON object.

    python bench/bench_controllers.py [--cases N]
"""

from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from bench_core import missions  # noqa: E402

from dockctl.campaign.controllers import controllers  # noqa: E402
from dockctl.sim.mission import simulate, warm  # noqa: E402


def us_per_step(variant: str, n: int) -> tuple[float, list[str]]:
    cases = [
        s.model_copy(update={"control": s.control.model_copy(update={"variant": variant})})
        for s in missions(n)
    ]
    simulate(cases[:1], [0])  # its hooks loaded
    t0 = time.perf_counter()
    results = simulate(cases, list(range(n)))
    wall = time.perf_counter() - t0
    steps = sum(round(r.end_time_s / s.dt) for r, s in zip(results, cases, strict=True))
    return 1e6 * wall / steps, [r.outcome for r in results]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", type=int, default=18)
    n = ap.parse_args().cases
    warm()
    out, outcomes = {}, {}
    for variant in ("paper", "robust", "los_pid", "los_pid_py"):
        if variant not in controllers():
            continue  # the example not installed
        out[variant], outcomes[variant] = us_per_step(variant, n)
        print(f"{variant:>11}: {out[variant]:8.2f} us a step")
    doc = {f"us_per_step_{k}": round(v, 2) for k, v in out.items()}
    if "los_pid_py" in out:
        doc["python_twin_slowdown"] = round(out["los_pid_py"] / out["los_pid"], 1)
        doc["twin_same_outcomes"] = outcomes["los_pid_py"] == outcomes["los_pid"]
    print(json.dumps(doc))


if __name__ == "__main__":
    main()
