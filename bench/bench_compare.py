"""How often `dockctl compare` calls a campaign different from itself under other seeds.

One run of a campaign whose cases dock about three times in four (a docking from a drawn
offset and camera noise, judged on a drawn landing threshold; pseudo-random draws) is cut
into 2 x K blocks of N consecutive cases. Each block is what a run of N cases with another
--seed would be (independent draws and noise from the same distributions), so each of the K
pairs of blocks is "A against itself with other seeds", compared as two samples (Fisher's
exact test at alpha 0.05). The share called different should be at most alpha, and near it.

    python bench/bench_compare.py [--cases N] [--comparisons K] [-j JOBS]

The last line printed is a JSON object.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from dockctl.report import compare as c
from dockctl.report.metrics import wilson_interval
from dockctl.report.table import Table

CAMPAIGN = """
name: other_seeds
seed: {seed}
base: {{steps: docking, start: {{x: 0.5, y: 0.5}}, current: {{speed: 0.0}}, time_limit_s: 30}}
monte_carlo:
  cases: {cases}
  sampler: random
  params:
    start.x: {{dist: uniform, low: -1.0, high: 1.0}}
    start.y: {{dist: uniform, low: -1.0, high: 1.0}}
    camera.pixel_noise_px: {{dist: uniform, low: 0.0, high: 2.0}}
    success.landing_offset_m: {{dist: uniform, low: 0.0001, high: 0.004}}
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=200, help="cases a side")
    ap.add_argument("--comparisons", type=int, default=200)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("-j", "--jobs", type=int, default=2)
    args = ap.parse_args()
    n, k = args.cases, args.comparisons
    with tempfile.TemporaryDirectory() as tmp:
        f = Path(tmp) / "c.yaml"
        f.write_text(CAMPAIGN.format(seed=args.seed, cases=2 * n * k))
        t0 = time.perf_counter()
        cmd = [sys.executable, "-m", "dockctl", "run", str(f), "-o", f"{tmp}/r", "-q"]
        subprocess.run([*cmd, "--logs", "none", "--no-report", "-j", str(args.jobs)], check=True)
        wall = time.perf_counter() - t0
        whole = c.Side.of(Table(Path(tmp) / "r" / "cases.parquet"), "all")
    apart = c.Pairing(np.empty(0, np.int64), np.empty(0, np.int64), "other seeds")
    called, p_values = 0, []
    for j in range(k):
        a = whole.take(np.arange(2 * j * n, (2 * j + 1) * n))
        b = whole.take(np.arange((2 * j + 1) * n, (2 * j + 2) * n))
        doc = c.compare(a, b, apart)
        called += doc["verdict"] != "no significant difference"
        p_values.append(doc["success"]["p_value"])
    lo, hi = wilson_interval(called, k)
    result = {
        "cases_a_side": n,
        "comparisons": k,
        "success_rate": float(whole.success.mean()),
        "alpha": c.ALPHA,
        "called_different": called / k,
        "called_different_ci95": [lo, hi],
        "median_p_value": float(np.median(p_values)),
        "run_wall_s": round(wall, 1),
    }
    print(json.dumps(result))


if __name__ == "__main__":
    main()
