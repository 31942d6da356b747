"""MCAP logging cost: writing one 60 s whole mission at the default 50 Hz record rate, its size
(with ideal sensors, and with the filtered mode's, whose samples are logged as they arrive;
and in the ROS 2 form),
the wall-time overhead of logging every case of scenarios/current_sweep.yaml (both runs
without report.html, alternating, best of 5), and the main job as a whole process
(`dockctl run scenarios/current_sweep.yaml`, default logs and report, cache warm, best of 5).

The last line printed is a JSON object with the figures.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from dockctl.campaign.scenario import Scenario
from dockctl.logs import CaseLog, LoggedCase
from dockctl.sim.mission import simulate
from dockctl.sim.row import case_row

ROOT = Path(__file__).resolve().parent.parent


def write_one(tmp: Path, repeats: int = 5, form: str = "foxglove", **fields) -> tuple[float, float]:
    """(seconds to write, MB on disk) of one whole mission's log in form, best of repeats."""
    s = Scenario(current={"speed": 0.2, "direction_deg": 150}, time_limit_s=60.0, **fields)
    [r] = simulate([s], record=True)
    row = case_row("c0000", {}, 0, r, "logs/c0000.mcap")
    best = float("inf")
    path = tmp / "c0000.mcap"
    for _ in range(repeats):
        t0 = time.perf_counter()
        with CaseLog(path, LoggedCase("c0000", 0, "bench", {}, s), form) as log:
            log.write(r, row)
        best = min(best, time.perf_counter() - t0)
    return best, path.stat().st_size / 1e6


def sweep_wall(tmp: Path, logs: str | None) -> float:
    cmd = [sys.executable, "-m", "dockctl", "run", str(ROOT / "scenarios/current_sweep.yaml")]
    cmd += ["-o", str(tmp / str(logs)), "--force"]
    if logs is not None:
        cmd += ["--logs", logs, "--no-report"]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        w, mb = write_one(tmp)
        print(f"one 60 s mission at 50 Hz: {w:.3f} s to write, {mb:.2f} MB")
        w_f, mb_f = write_one(tmp, navigation={"mode": "filtered"})
        print(f"the same with the filtered mode's sensors: {w_f:.3f} s to write, {mb_f:.2f} MB")
        w_r, mb_r = write_one(tmp, form="ros2")
        print(f"the first in the ROS 2 form (--log-format ros2): {w_r:.3f} s, {mb_r:.2f} MB")
        walls: dict[str | None, list[float]] = {"none": [], "all": [], None: []}
        for _ in range(5):
            for logs in walls:
                walls[logs].append(sweep_wall(tmp, logs))
        plain, logged, main_job = (min(walls[k]) for k in ("none", "all", None))
        overhead = logged / plain - 1
        print(f"current_sweep: {plain:.1f} s without logs, {logged:.1f} s with all logs")
        print(f"logging overhead: +{100 * overhead:.0f}%; the main job: {main_job:.2f} s")
    print(
        json.dumps(
            {
                "write_s_per_case": round(w, 4),
                "mb_per_case": round(mb, 3),
                "write_s_per_filtered_case": round(w_f, 4),
                "mb_per_filtered_case": round(mb_f, 3),
                "write_s_per_case_ros2": round(w_r, 4),
                "mb_per_case_ros2": round(mb_r, 3),
                "sweep_logging_overhead": round(overhead, 3),
                "main_job_wall_s": round(main_job, 3),
            }
        )
    )


if __name__ == "__main__":
    main()
