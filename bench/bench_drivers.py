"""The failure drivers' family-wise verdict over many synthetic campaigns (issue 47's bar).

    .venv/bin/python bench/bench_drivers.py [campaigns]

Each campaign has 200 cases and 37 drawn parameters (rough_sea.yaml draws as many), failing
about one in ten: at random (no parameter matters), or where one parameter is high. Prints
how many campaigns show "explains failures" for any parameter when none matters (at most 5%
is the bar), how many find the deciding parameter first and explain by it (at least 95%),
and the time a campaign's drivers take; the JSON last line holds the figures.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from test_drivers import campaign  # noqa: E402

from dockctl.report.drivers import failure_drivers  # noqa: E402
from dockctl.report.summary import explains  # noqa: E402


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 200
    t0 = time.perf_counter()
    null = sum(
        any(explains(d) == "explains failures" for d in failure_drivers(*campaign(s, False)))
        for s in range(n)
    )
    seconds = (time.perf_counter() - t0) / n
    found = 0
    for s in range(n):
        top = failure_drivers(*campaign(10_000 + s, True))[0]
        found += top["param"] == "p0" and explains(top) == "explains failures"
    print(f"no parameter matters: {null} of {n} campaigns show one that explains failures")
    print(f"one parameter decides: found first and explaining in {found} of {n}")
    print(json.dumps({"campaigns": n, "false_rate": null / n, "power": found / n, "s": seconds}))


if __name__ == "__main__":
    main()
