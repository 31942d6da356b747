"""Campaign throughput: the 1000-case Monte-Carlo campaign without logs at -j 1 and -j 2 and
on a Dask LocalCluster of 2 workers (if the dask extra is installed), at_sea.yaml and
moving_sea.yaml at -j 2, and the peak memory (all processes together) of a 10,000-case
campaign.

Runs the real `dockctl run` command, -j 1 and -j 2 alternately REPEATS times, and keeps the
best wall time of each (this machine's neighbours make single runs vary by 20% and more).
The last line printed is a JSON object with the figures.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import yaml

ROOT = Path(__file__).resolve().parent.parent
MC = ROOT / "scenarios" / "monte_carlo.yaml"
AT_SEA = ROOT / "scenarios" / "at_sea.yaml"  # sensors, navigation filter, robust laws
MOVING_SEA = ROOT / "scenarios" / "moving_sea.yaml"  # and a current that varies, thrusters
REPEATS = 3


def _tree_rss_kib(pid: int) -> int:
    """Resident memory of a process and all its descendants [KiB]."""
    total, stack = 0, [pid]
    while stack:
        p = stack.pop()
        try:
            status = Path(f"/proc/{p}/status").read_text()
            total += int(next(x for x in status.splitlines() if x.startswith("VmRSS")).split()[1])
            for task in Path(f"/proc/{p}/task").iterdir():
                stack += [int(c) for c in (task / "children").read_text().split()]
        except (OSError, StopIteration):
            continue
    return total


def run(campaign: Path, jobs: int, out: Path, *extra: str) -> tuple[float, int, float]:
    """(wall time [s], case-steps, peak tree RSS [MiB]) of one `dockctl run`."""
    cmd = [sys.executable, "-m", "dockctl", "run", str(campaign), "-o", str(out)]
    cmd += ["-j", str(jobs), "--logs", "none", "--force", *extra]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    peak = [0]

    def sample() -> None:
        while proc.poll() is None:
            peak[0] = max(peak[0], _tree_rss_kib(proc.pid))
            time.sleep(0.2)

    th = threading.Thread(target=sample, daemon=True)
    th.start()
    code = proc.wait()
    wall = time.perf_counter() - t0
    th.join()
    if code not in (0, 1):
        raise SystemExit(f"dockctl run exited {code}")
    dt = yaml.safe_load((out / "campaign.yaml").read_text())["base"]["dt"]
    end = pq.read_table(out / "cases.parquet", columns=["end_time_s"]).column(0).to_numpy()
    steps = int(np.round(end / dt).sum())
    return wall, steps, peak[0] / 1024


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        w1 = w2 = w_sea = w_moving = w_dask = float("inf")
        try:
            import distributed  # noqa: F401

            dask = True
        except ImportError:
            dask = False
        for _ in range(REPEATS):
            w, steps, _ = run(MC, 1, tmp / "j1")
            w1 = min(w1, w)
            w, steps2, _ = run(MC, 2, tmp / "j2")
            w2 = min(w2, w)
            w, steps_sea, _ = run(AT_SEA, 2, tmp / "sea")
            w_sea = min(w_sea, w)
            w, steps_moving, _ = run(MOVING_SEA, 2, tmp / "moving")
            w_moving = min(w_moving, w)
            if dask:
                w, _, _ = run(MC, 2, tmp / "dask", "--executor", "dask")
                w_dask = min(w_dask, w)
        print(f"1000 cases, -j 1: {w1:7.1f} s  {steps / w1:10,.0f} case-steps/s (best)")
        print(f"1000 cases, -j 2: {w2:7.1f} s  {steps2 / w2:10,.0f} case-steps/s (best)")
        print(f"speed-up -j 2 over -j 1: {w1 / w2:.2f}x ({steps} case-steps)")
        if dask:
            print(f"1000 cases, Dask LocalCluster of 2: {w_dask:7.1f} s ({w_dask / w2 - 1:+.1%})")
        sea = steps_sea / w_sea
        print(f"at_sea, -j 2: {w_sea:7.1f} s  {sea:10,.0f} case-steps/s (best),")
        print(f"  {sea / (steps2 / w2):.2f} of monte_carlo's ({steps_sea} case-steps)")
        moving = steps_moving / w_moving
        print(f"moving_sea, -j 2: {w_moving:7.1f} s  {moving:10,.0f} case-steps/s (best),")
        print(f"  {moving / sea:.2f} of at_sea's ({steps_moving} case-steps)")
        big = yaml.safe_load(MC.read_text())
        big["name"] = "monte_carlo_10k"
        big["monte_carlo"]["cases"] = 10_000
        big["base"]["time_limit_s"] = 20.0  # memory does not grow with mission length
        big_file = tmp / "mc10k.yaml"
        big_file.write_text(yaml.safe_dump(big))
        w10, steps10, peak = run(big_file, 2, tmp / "k10")
        print(f"10,000 cases (20 s limit), -j 2: {w10:.1f} s, peak memory {peak:.0f} MiB")
    print(
        json.dumps(
            {
                "wall_s_j1": round(w1, 2),
                "wall_s_j2": round(w2, 2),
                "wall_s_dask_j2": round(w_dask, 2) if dask else None,
                "dask_overhead": round(w_dask / w2 - 1, 3) if dask else None,
                "case_steps_per_s_j2": round(steps2 / w2),
                "speedup_j2": round(w1 / w2, 3),
                "case_steps_per_s_at_sea_j2": round(sea),
                "at_sea_vs_monte_carlo": round(sea / (steps2 / w2), 3),
                "case_steps_per_s_moving_sea_j2": round(moving),
                "moving_sea_vs_at_sea": round(moving / sea, 3),
                "peak_rss_mib_10k": round(peak, 1),
            }
        )
    )


if __name__ == "__main__":
    main()
