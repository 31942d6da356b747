"""The point model against pixels on a campaign (model.md sec. 6.4): rough_sea.yaml's draws
(its water to 1.2 /m and occlusion included) on the nested ArUco pattern, flown with the
rendered camera, with the point model as calibrated against it (the pattern's calibration)
and with the point model uncalibrated (the contrast model of sec. 6.1 and the drawn pixel
noise); the same draws and seeds each (common random numbers), paired by `dockctl compare`.
Target: rendered against calibrated, no significant difference in success (exact McNemar,
5%) and the p50 and p99 landing offsets within 20%. The last line printed is a JSON object.

    python bench/bench_camera_check.py [CASES] [DIR]
"""

from __future__ import annotations

import contextlib
import io
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from dockctl.cli.main import invoke

ROUGH = Path(__file__).resolve().parent.parent / "scenarios" / "rough_sea.yaml"
MARKERS = ("camera.pattern.markers=aruco_nested",)
WAYS = {
    "rendered": (*MARKERS, "camera.model=rendered"),
    "calibrated": MARKERS,
    "uncalibrated": (*MARKERS, "camera.detection.calibration=none"),
}


def run(way: str, cases: int, out: Path) -> float:
    """The campaign flown that way into out; its wall time [s]."""
    sets = [a for kv in (*WAYS[way], f"monte_carlo.cases={cases}") for a in ("--set", kv)]
    t0 = time.perf_counter()
    code = invoke(["run", str(ROUGH), *sets, "--logs", "none", "-o", str(out), "-q", "--force"])
    if code not in (0, 1):
        raise SystemExit(f"dockctl run ({way}) exited {code}")
    return time.perf_counter() - t0


def compared(a: Path, b: Path) -> dict:
    """`dockctl compare A B --json`."""
    text = io.StringIO()
    with contextlib.redirect_stdout(text):
        invoke(["compare", str(a), str(b), "--json", "--paired"])
    return json.loads(text.getvalue())


def offsets(run_dir: Path) -> tuple[float, float]:
    """The p50 and p99 landing offsets [m] of the cases that touched down."""
    x = pq.read_table(run_dir / "cases.parquet", columns=["landing_offset_m"]).column(0)
    v = np.array([o for o in x.to_pylist() if o is not None])
    return float(np.percentile(v, 50)), float(np.percentile(v, 99))


def main() -> None:
    cases = int(sys.argv[1]) if len(sys.argv) > 1 else 500
    keep = Path(sys.argv[2]) if len(sys.argv) > 2 else None
    with tempfile.TemporaryDirectory() as tmp:
        root = keep or Path(tmp)
        dirs = {way: root / way for way in WAYS}
        wall = {way: round(run(way, cases, d), 1) for way, d in dirs.items()}
        out: dict = {"cases": cases, "wall_s": wall}
        p50r, p99r = offsets(dirs["rendered"])
        for way in ("calibrated", "uncalibrated"):
            doc = compared(dirs["rendered"], dirs[way])
            p50, p99 = offsets(dirs[way])
            row = {
                "success": doc["success"],
                "p50_offset_ratio": round(p50 / p50r, 3),
                "p99_offset_ratio": round(p99 / p99r, 3),
            }
            out[way] = row
            s = doc["success"]
            print(f"rendered against {way}: {json.dumps(s)}")
            print(
                f"  landing offset p50 {p50r:.4f} against {p50:.4f} m ({p50 / p50r:.2f}), "
                f"p99 {p99r:.4f} against {p99:.4f} m ({p99 / p99r:.2f})"
            )
        print(json.dumps(out))


if __name__ == "__main__":
    main()
