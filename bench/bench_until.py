"""Campaigns that stop when the answer is known (monte_carlo.until; issue 47's bar): real
runs of a campaign whose success rate is known, asked "is it above 0.99?".

    .venv/bin/python bench/bench_until.py [seeds]

The campaign (CAMPAIGN) flies step 1 from near the platform, which every case does, except
those drawn a time limit of 0.05 s, which none does: its success rate is the weight of the
long limit, 0.998 or 0.985. Each rate runs that many seeds (200 by default) through
dockctl.run with `until: {success_rate_above: 0.99}` (at most MAX_CASES[rate] cases):
- at 0.998: the cases each took to answer, against the fixed-size campaigns that answer the
  same question at the same confidence with 95% power: the exact one-sided binomial test
  at 5%, and the Wilson interval dockctl reports for a fixed-size campaign (its lower end
  above 0.99);
- at 0.985: how often it wrongly claimed "above 0.99" (at most 5%).
The JSON last line holds the figures.
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.stats import binom

import dockctl
from dockctl.report.metrics import wilson_interval

CAMPAIGN = """\
name: known_rate
seed: 0
base:
  steps: predock
  start: {x: -0.3, y: 0.0, heading_deg: 0}
monte_carlo:
  cases: 1
  params:
    start.y: {dist: uniform, low: -0.2, high: 0.2}
    time_limit_s: {dist: choice, values: [60, 0.05], weights: [RATE, FAILING]}
  until: {success_rate_above: 0.99}
"""
THRESHOLD, POWER = 0.99, 0.95
MAX_CASES = {0.998: 20_000, 0.985: 3_000}


def _campaigns(rate: float, seeds: int, folder: Path) -> list[dict]:
    text = CAMPAIGN.replace("RATE", str(rate)).replace("FAILING", f"{1 - rate:.6g}")
    f = folder / f"rate_{rate}.yaml"
    f.write_text(text)
    out = []
    for seed in range(1, seeds + 1):
        run = dockctl.run(
            f,
            output=folder / f"{rate}-{seed}",
            seed=seed,
            jobs=2,
            logs="none",
            report=False,
            force=True,
            set=[f"monte_carlo.cases={MAX_CASES[rate]}"],
        )
        out.append(run.summary["aggregate"]["until"])
    return out


def _fixed_size(rate: float, claims) -> int:
    """The fewest cases of a fixed-size campaign whose claim (failures -> above?) is made
    with probability POWER at rate."""
    for n in range(10, 20_000):
        f = np.arange(n + 1)
        shown = claims(n, f)
        if binom.pmf(f, n, 1 - rate)[shown].sum() >= POWER:
            return n
    raise AssertionError("no fixed size within 20,000")


def _exact(n: int, f: np.ndarray) -> np.ndarray:
    """The one-sided exact binomial test at 5%: P(F <= f | rate 0.99) <= 0.05."""
    return binom.cdf(f, n, 1 - THRESHOLD) <= 0.05


def _wilson(n: int, f: np.ndarray) -> np.ndarray:
    return np.array([wilson_interval(n - k, n)[0] > THRESHOLD for k in f])


def main(seeds: int = 200) -> dict:
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        high = _campaigns(0.998, seeds, Path(tmp))
        low = _campaigns(0.985, seeds, Path(tmp))
    took = np.array([v["cases"] for v in high])
    answers = [v["answer"] for v in low]
    out = {
        "seeds": seeds,
        "rate_0998": {
            "answered_above": sum(v["answer"] == "above" for v in high),
            "cases_median": float(np.median(took)),
            "cases_mean": float(took.mean()),
            "cases_p90": float(np.percentile(took, 90)),
            "fixed_exact_test_95_power": _fixed_size(0.998, _exact),
            "fixed_wilson_95_power": _fixed_size(0.998, _wilson),
        },
        "rate_0985": {
            "wrongly_above": answers.count("above") / seeds,
            "not_above": answers.count("not above"),
            "not_answered": answers.count("not answered"),
            "max_cases": MAX_CASES[0.985],
        },
        "seconds": round(time.perf_counter() - t0, 1),
    }
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200)
