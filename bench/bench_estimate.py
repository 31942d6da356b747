"""`dockctl estimate` against brute force, on the robust variant in a current near its limit.

1. About 1e-2 (scenarios/rare_failure.yaml with the current's speed normal(0.5, 0.1) m/s):
   a plain run of --cases cases (`dockctl run`, its table's failures and their Wilson
   interval), and under each --seeds `dockctl estimate --method importance`, which gives the
   subset simulation's estimate and then importance sampling's; they agree with the plain run
   when each interval holds the other's estimate.
2. About 1e-4 (scenarios/rare_failure.yaml as shipped): the same under each --seeds, the
   runs against the plain Monte-Carlo runs each coefficient of variation would take,
   (1 - p) / (p cv^2), and the spread of the estimates over the seeds against the coefficient
   of variation they state.

    python bench/bench_estimate.py [--cases N] [--seeds 1,2,3] [-j JOBS]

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
import pyarrow.parquet as pq

from dockctl.report.metrics import wilson_interval

ROOT = Path(__file__).resolve().parent.parent
RARE = ROOT / "scenarios" / "rare_failure.yaml"
NEAR_1E2 = "monte_carlo.params.current.speed={dist: normal, mean: 0.5, std: 0.1}"


def dockctl(*args: str) -> str:
    return subprocess.run(
        [sys.executable, "-m", "dockctl", *args], check=True, capture_output=True, text=True
    ).stdout


def estimates(seed: int, jobs: int, *sets: str) -> list[dict]:
    """The subset simulation's estimate and importance sampling's, of one search."""
    t0 = time.perf_counter()
    extra = [a for s in sets for a in ("--set", s)]
    args = ("--seed", str(seed), "-j", str(jobs), "--method", "importance", "--json")
    doc = json.loads(dockctl("estimate", str(RARE), *args, *extra))
    wall = round(time.perf_counter() - t0, 1)
    keep = ("method", "probability", "ci95", "cv", "runs", "brute_force_runs")
    return [{"seed": seed, **{k: d[k] for k in keep}, "wall_s": wall} for d in (doc["subset"], doc)]


def brute_force(cases: int, jobs: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        dockctl(
            "run", str(RARE), "-o", f"{tmp}/r", "-q", "--logs", "none", "--no-report",
            "-j", str(jobs), "--set", NEAR_1E2, "--set", f"monte_carlo.cases={cases}",
        )  # fmt: skip
        wall = time.perf_counter() - t0
        success = pq.read_table(Path(tmp) / "r" / "cases.parquet", columns=["success"])
    failed = int((~success.column(0).to_numpy()).sum())
    lo, hi = wilson_interval(failed, cases)
    return {
        "runs": cases,
        "failed": failed,
        "probability": failed / cases,
        "ci95": [lo, hi],
        "wall_s": round(wall, 1),
    }


def _rate(r: dict) -> str:
    return f"{r['probability']:.3g} ({r['ci95'][0]:.3g}-{r['ci95'][1]:.3g})"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=10000, help="cases of the plain run near 1e-2")
    ap.add_argument("--seeds", default="1,2,3,4,5")
    ap.add_argument("-j", "--jobs", type=int, default=2)
    args = ap.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    plain = brute_force(args.cases, args.jobs)
    near = [r for s in seeds for r in estimates(s, args.jobs, NEAR_1E2)]
    for r in near:
        r["agrees"] = bool(
            r["ci95"][0] <= plain["probability"] <= r["ci95"][1]
            and plain["ci95"][0] <= r["probability"] <= plain["ci95"][1]
        )
        verdict = "agree" if r["agrees"] else "DISAGREE"
        print(f"1e-2, {r['method']}, seed {r['seed']}: {_rate(r)} in {r['runs']} runs; plain "
              f"{_rate(plain)} in {plain['runs']}: {verdict}")  # fmt: skip
    rare = [r for s in seeds for r in estimates(s, args.jobs)]
    spread = {}
    for method in ("subset", "importance"):
        ours = [r for r in rare if r["method"] == method]
        p = np.array([r["probability"] for r in ours])
        spread[method] = {
            "mean": float(p.mean()),
            "spread": float(p.std(ddof=1) / p.mean()),
            "stated_cv": float(np.median([r["cv"] for r in ours])),
        }
    for r in rare:
        bf = r["brute_force_runs"]
        r["share_of_brute_force"] = r["runs"] / bf if bf else None
        print(f"1e-4, {r['method']}, seed {r['seed']}: {_rate(r)}, cv {r['cv']:.2f}, {r['runs']} "
              f"runs against {bf} plain")  # fmt: skip
    doc = {"near_1e-2": {"plain": plain, "searches": near}, "rare_failure": rare, "spread": spread}
    print(json.dumps(doc))


if __name__ == "__main__":
    main()
