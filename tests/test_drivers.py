"""Failure drivers (report.drivers): the distance is scipy's, and the verdict holds at 5% for
the whole family of drawn parameters (Westfall and Young), not for each one."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from dockctl.report.drivers import MIN_GROUP, drivers_note, failure_drivers
from dockctl.report.metrics import Columns
from dockctl.report.summary import explains

PARAMS = 37  # rough_sea.yaml draws as many
CASES = 200


def _columns(arrays: dict, params: dict) -> Columns:
    """Columns of a table held in memory: these arrays, these parameters."""

    class InMemory:
        layout = SimpleNamespace(params=tuple(params.items()), saturation=())
        column = staticmethod(arrays.__getitem__)

        def __len__(self) -> int:
            return len(arrays["success"])

    return Columns(InMemory())


def test_the_ks_distance_is_scipys():
    from scipy.stats import ks_2samp

    rng = np.random.default_rng(3)
    x = rng.normal(size=300)
    x[:40] = np.round(x[:40], 1)  # ties
    failed = rng.random(300) < 0.2 + 0.3 * (x > 0.5)
    [d] = failure_drivers(_columns({"success": ~failed, "param.p": x}, {"p": "float"}), ["p"])
    assert abs(d["distance"] - ks_2samp(x[failed], x[~failed]).statistic) < 1e-9


def campaign(seed: int, decisive: bool) -> tuple[Columns, list[str]]:
    """CASES cases of PARAMS uniform parameters (one of them a choice of four), failing about
    one in ten: at random, or (decisive) where p0 is high, with a little noise."""
    rng = np.random.default_rng(seed)
    x = rng.random((PARAMS, CASES))
    x[-1] = np.floor(4 * x[-1])  # a choice: total variation rather than KS
    failed = (x[0] > 0.9) ^ (rng.random(CASES) < 0.02) if decisive else rng.random(CASES) < 0.1
    arrays = {"success": ~failed, **{f"param.p{k}": x[k] for k in range(PARAMS)}}
    kinds = {f"p{k}": "float" for k in range(PARAMS - 1)} | {f"p{PARAMS - 1}": "choice"}
    return _columns(arrays, kinds), list(kinds)


def test_no_parameter_explains_failures_that_no_parameter_causes():
    """Of 37 parameters with no effect, tested one at a time at 5%, about two would pass by
    chance in every campaign; at 5% for the family, few campaigns show any."""
    flagged = sum(
        any(explains(d) == "explains failures" for d in failure_drivers(*campaign(s, False)))
        for s in range(30)
    )
    assert flagged <= 5  # expected 1.5 of 30 at 5%; bench/bench_drivers.py counts 200


def test_the_parameter_that_decides_the_failures_is_found():
    found = 0
    for s in range(20):
        drivers = failure_drivers(*campaign(1000 + s, True))
        found += drivers[0]["param"] == "p0" and explains(drivers[0]) == "explains failures"
        assert all(d["chance95"] == drivers[0]["chance95"] for d in drivers)  # the family's
    assert found >= 19


def test_too_few_failures_are_not_ranked_and_the_summary_says_why():
    c, drawn = campaign(7, False)
    success = np.ones(CASES, bool)
    success[: MIN_GROUP - 1] = False
    few = _columns(
        {**{f"param.{p}": c[f"param.{p}"] for p in drawn}, "success": success}, dict(c.params)
    )
    assert failure_drivers(few, drawn) == []
    assert drivers_note(few, drawn) == (
        f"too few to rank: {MIN_GROUP - 1} failed of {CASES} cases, fewer than {MIN_GROUP}; "
        "no relabelling of so few cases tells a parameter that drives the failures from chance"
    )
