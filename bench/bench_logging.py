"""MCAP logging cost: writing one 60 s whole mission at the default 50 Hz record rate, its size,
and the wall-time overhead of logging every case of scenarios/current_sweep.yaml.

The last line printed is a JSON object with the figures.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from dockctl import mcaplog
from dockctl.metrics import case_row
from dockctl.scenario import Scenario
from dockctl.sim.mission import simulate

ROOT = Path(__file__).resolve().parent.parent


def write_one(tmp: Path, repeats: int = 5) -> tuple[float, float]:
    """(seconds to write, MB on disk) of one whole mission's log, best of repeats."""
    s = Scenario(current={"speed": 0.2, "direction_deg": 150}, time_limit_s=60.0)
    [r] = simulate([s], record=True)
    row = case_row("c0000", {}, 0, r, "logs/c0000.mcap")
    best = float("inf")
    path = tmp / "c0000.mcap"
    for _ in range(repeats):
        t0 = time.perf_counter()
        with mcaplog.CaseLog(path, mcaplog.LoggedCase("c0000", 0, "bench", {}, s)) as log:
            log.write(r, row)
        best = min(best, time.perf_counter() - t0)
    return best, path.stat().st_size / 1e6


def sweep_wall(tmp: Path, logs: str) -> float:
    cmd = [sys.executable, "-m", "dockctl", "run", str(ROOT / "scenarios/current_sweep.yaml")]
    cmd += ["-o", str(tmp / logs), "--logs", logs, "--force"]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        w, mb = write_one(tmp)
        print(f"one 60 s mission at 50 Hz: {w:.3f} s to write, {mb:.2f} MB")
        plain = min(sweep_wall(tmp, "none") for _ in range(3))
        logged = min(sweep_wall(tmp, "all") for _ in range(3))
        overhead = logged / plain - 1
        print(f"current_sweep: {plain:.1f} s without logs, {logged:.1f} s with all logs")
        print(f"logging overhead: +{100 * overhead:.0f}%")
    print(
        json.dumps(
            {
                "write_s_per_case": round(w, 4),
                "mb_per_case": round(mb, 3),
                "sweep_logging_overhead": round(overhead, 3),
            }
        )
    )


if __name__ == "__main__":
    main()
