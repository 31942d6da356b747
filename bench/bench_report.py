"""What report.html adds to a run: `dockctl run` as a whole process with and without
--no-report, alternating, best of N each, for scenarios/current_sweep.yaml (default logs) and
for the 1000 cases of scenarios/monte_carlo.yaml (-j 2); and the time to draw each report
again from its run directory (`dockctl report DIR -o FILE`).

The last line printed is a JSON object with the figures.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def wall(args: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "dockctl", *args], check=True, capture_output=True)
    return time.perf_counter() - t0


def added(scenario: str, tmp: Path, repeats: int, extra: list[str]) -> dict[str, float]:
    base = ["run", str(ROOT / "scenarios" / scenario), "-q", "--force", *extra]
    with_, without = [], []
    for k in range(repeats):
        with_.append(wall([*base, "-o", str(tmp / f"with{k}")]))
        without.append(wall([*base, "-o", str(tmp / f"without{k}"), "--no-report"]))
    redraw = min(
        wall(["report", str(tmp / "with0"), "-o", str(tmp / "r.html")]) for _ in range(repeats)
    )
    return {
        "wall_s_with_report": round(min(with_), 3),
        "wall_s_without_report": round(min(without), 3),
        "report_added_s": round(min(with_) - min(without), 3),
        "report_command_s": round(redraw, 3),
    }


def main() -> None:
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        sweep = added("current_sweep.yaml", tmp / "sweep", 5, [])
        mc = added("monte_carlo.yaml", tmp / "mc", 2, ["-j", "2"])
    out = {f"current_sweep_{k}": v for k, v in sweep.items()}
    out |= {f"monte_carlo_{k}": v for k, v in mc.items()}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
