"""How often each `dockctl estimate` method's 95% interval holds the truth (issue 47's bar:
at least 93%), on limit states of known failure probability 1e-2, 1e-4 and 1e-6.

    .venv/bin/python bench/bench_coverage.py [searches]

The limit states are those of tests/test_estimate.py in three dimensions: a plane, g = beta -
(z1 + z2) / sqrt 2, and the same with half of g's variance made by the case's noise seed
alone (as a simulated margin's noise makes it), P(g < 0) = Phi(-beta) for both. Each method
runs that many independent searches of each (200 by default); plain Monte-Carlo runs where
its runs stay within ten million. Prints a table, and the JSON last line holds it.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np
from scipy.stats import norm

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from test_estimate import fresh_seeds, known  # noqa: E402

from dockctl.search.rare import importance_sampling, monte_carlo, subset_simulation  # noqa: E402

PROBABILITIES = (1e-2, 1e-4, 1e-6)
LIMIT_STATES = {"plane": None, "noisy plane": 0.5}
MC_RUNS = 10_000_000  # plain Monte-Carlo's runs at most, over all its searches


def _plain(g, dims, seeds, rng, p: float):
    return monte_carlo(g, dims, seeds, rng, int(round(100 / p)))  # about 100 failures


METHODS = {"subset": subset_simulation, "importance": importance_sampling, "monte-carlo": _plain}


def coverage(method: str, p: float, share: float | None, n: int) -> dict:
    g = known(float(norm.isf(p)), share)
    f = METHODS[method]
    t0, held, runs = time.perf_counter(), 0, 0
    for k in range(n):
        rng, seeds = np.random.default_rng(k), fresh_seeds(k << 24)
        r = f(g, 3, seeds, rng, p) if method == "monte-carlo" else f(g, 3, seeds, rng)
        lo, hi = r["ci95"]
        held += lo <= p <= (hi if hi is not None else np.inf)
        runs += r["runs"]
    return {"held": held / n, "runs": runs // n, "s": (time.perf_counter() - t0) / n}


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 200
    table = []
    for name, share in LIMIT_STATES.items():
        for p in PROBABILITIES:
            for method in METHODS:
                if method == "monte-carlo" and n * 100 / p > MC_RUNS:
                    continue
                row = {
                    "limit_state": name,
                    "p": p,
                    "method": method,
                    **coverage(method, p, share, n),
                }
                table.append(row)
                print(
                    f"{name:12s} {p:7.0e} {method:12s} held {row['held']:6.1%}  "
                    f"runs {row['runs']:>9,}  {row['s'] * 1e3:7.1f} ms a search",
                    flush=True,
                )
    print(json.dumps({"searches": n, "table": table}))


if __name__ == "__main__":
    main()
