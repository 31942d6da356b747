"""The rendered camera's cost (model.md sec. 6.4) on one core: one 640 x 480 frame drawn
(vision.render) and read by OpenCV's detector, each timed apart, over poses from the DP plane
to touchdown in clear to turbid water; then the rendered at-sea campaign's case rate, its
cases run one after another in this process. Target: a frame drawn and read in at most 5 ms.
The last line printed is a JSON object.

    python bench/bench_camera.py [FRAMES] [CASES]
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import cv2  # noqa: E402
import numpy as np  # noqa: E402

from dockctl.campaign.scenario import Scenario  # noqa: E402
from dockctl.cli.main import invoke  # noqa: E402
from dockctl.sim.core.frames import rot_zyx  # noqa: E402
from dockctl.sim.mission import warm  # noqa: E402
from dockctl.sim.pack import pack  # noqa: E402
from dockctl.vision.frames import renderer  # noqa: E402

AT_SEA = Path(__file__).resolve().parent.parent / "scenarios" / "at_sea.yaml"
RENDERED = ("camera.model=rendered", "camera.pattern.markers=aruco_nested")


def poses(n: int, seed: int = 1) -> list[tuple]:
    """(water c, R, d, v, w): heights 0.3-3 m, 0.2 m off, tilts of 0.1 rad, moving."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        R = np.empty((3, 3))
        rot_zyx(*rng.uniform(-0.1, 0.1, 2), rng.uniform(-np.pi, np.pi), R)
        d = np.array([*rng.uniform(-0.2, 0.2, 2), rng.uniform(0.3, 3.0)])
        out.append((rng.uniform(0.15, 1.2), R, d, rng.normal(0, 0.1, 3), rng.normal(0, 0.05, 3)))
    return out


def frame_times(n: int) -> dict[str, float]:
    """Mean render and detect times [ms] of n frames, one water at a time."""
    render = detect = 0.0
    for k, (c, R, d, v, w) in enumerate(poses(n)):
        s = Scenario(camera={"model": "rendered", "pattern": {"markers": "aruco_nested"}})
        s = s.model_copy(update={"water": s.water.model_copy(update={"attenuation_per_m": c})})
        rend, det = renderer(pack([s])[0])
        rend.frame(R, d, v, w, k)  # the first frame of a renderer is not the one timed
        t0 = time.perf_counter()
        image = rend.frame(R, d, v, w, k)
        t1 = time.perf_counter()
        det.points(image)
        t2 = time.perf_counter()
        render, detect = render + t1 - t0, detect + t2 - t1
    return {"render_ms": 1e3 * render / n, "detect_ms": 1e3 * detect / n}


def case_rate(cases: int) -> float:
    """Cases a second of the rendered at_sea.yaml on one worker."""
    with tempfile.TemporaryDirectory() as tmp:
        sets = [a for kv in (*RENDERED, f"monte_carlo.cases={cases}") for a in ("--set", kv)]
        args = ["run", str(AT_SEA), *sets, "--logs", "none", "-o", tmp, "-q", "-j", "1", "--force"]
        t0 = time.perf_counter()
        code = invoke(args)
        wall = time.perf_counter() - t0
    if code not in (0, 1):
        raise SystemExit(f"dockctl run exited {code}")
    return cases / wall


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 300
    cases = int(sys.argv[2]) if len(sys.argv) > 2 else 20
    cv2.setNumThreads(1)
    warm()
    t = frame_times(n)
    total = t["render_ms"] + t["detect_ms"]
    print(f"one frame: render {t['render_ms']:.2f} ms + detect {t['detect_ms']:.2f} ms")
    rate = case_rate(cases)
    print(f"rendered at_sea.yaml: {rate:.3f} cases/s on one worker ({cases} cases)")
    out = {**{k: round(v, 3) for k, v in t.items()}, "frame_ms": round(total, 3)}
    print(json.dumps({**out, "target_ms": 5.0, "cases_per_s": round(rate, 4)}))


if __name__ == "__main__":
    main()
