"""The failure boundary found adaptively (`dockctl boundary`): for each point of the other axes,
where along one axis the success probability crosses each level (0.5 and 0.9 by default).

The success probability along the axis is taken to be logistic, p(v) = 1 / (1 + exp(-(v - m)
/ s)) rising or falling (the side that docks more often at the range's ends), with a flat prior
on its midpoint m and on log s. After each batch of runs the posterior over (m, s) is computed
on a grid from every run so far; the crossing of level L, v_L = m + s logit(L) (or m - s logit(L)
when p falls), has a posterior whose median is where the next batch runs and whose 2.5% and
97.5% quantiles are the crossing's interval. A level is settled when its interval is no wider
than the resolution, or lies beyond the range. The runs thus gather where p crosses the levels;
a grid spends the same runs at every value. (Mullins et al., ICRA 2017, search the performance
boundaries of underwater vehicles adaptively; this is the one-dimensional, model-based form.)

Each run is a fresh draw of the campaign's Monte-Carlo parameters with its own noise seed (the
same draws at every point of the other axes: common random numbers), so the repeats carry the
campaign's own randomness.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from dockctl.campaign import Campaign, Cases, MonteCarlo
from dockctl.campaign.models import Analysis
from dockctl.campaign.paths import with_overrides
from dockctl.search.runs import Runs

LEVELS = (0.5, 0.9)
REPEATS = 10  # runs of a batch at one value
MAX_RUNS = 500  # runs of one point of the other axes at most
_CELLS, _S = 12, 48  # the posterior grid: midpoints _CELLS a resolution, scales on a log grid


@dataclass
class Search:
    """The search along [lo, hi] at one point of the other axes: its runs and posterior."""

    lo: float
    hi: float
    resolution: float
    levels: Sequence[float] = LEVELS
    repeats: int = REPEATS
    max_runs: int = MAX_RUNS
    runs: dict[float, list[int]] = field(default_factory=dict)  # value: [successes, runs]

    @property
    def total(self) -> int:
        return sum(n for _, n in self.runs.values())

    def requests(self) -> list[float]:
        """The values the next batch runs at (each repeats times); none when it is done."""
        if not self.runs:
            return [self.lo, self.hi, 0.5 * (self.lo + self.hi)]
        room = (self.max_runs - self.total) // self.repeats  # values a batch may still run
        if room < 1:
            return []
        post = self.posterior()
        wanted = [post.median(L) for L in self.levels if not post.settled(L)]
        step = self.resolution / 8  # values this close are one value
        out: list[float] = []
        for v in wanted:
            v = min(max(round(v / step) * step, self.lo), self.hi)
            if all(abs(v - u) > step / 2 for u in out):
                out.append(v)
        return out[:room]

    def record(self, value: float, successes: int, runs: int) -> None:
        k, n = self.runs.get(value, [0, 0])
        self.runs[value] = [k + successes, n + runs]

    def posterior(self) -> Posterior:
        return Posterior.of(self.runs, self.lo, self.hi, self.resolution)

    def result(self) -> dict:
        post = self.posterior()
        return {
            "runs": self.total,
            "falls": post.falls,
            "crossings": [post.crossing(L) for L in self.levels],
            "evaluated": [
                {"value": v, "runs": n, "succeeded": k} for v, (k, n) in sorted(self.runs.items())
            ],
        }


@dataclass(frozen=True)
class Posterior:
    """The posterior of the logistic curve's midpoint m and scale s on a grid."""

    m: np.ndarray  # (M, S)
    s: np.ndarray
    w: np.ndarray  # weights, summing to 1
    falls: bool
    lo: float
    hi: float
    resolution: float

    @classmethod
    def of(cls, runs: dict[float, list[int]], lo: float, hi: float, res: float) -> Posterior:
        span = hi - lo
        m, s = np.meshgrid(
            np.linspace(lo - span, hi + span, min(4001, math.ceil(3 * span / res * _CELLS) + 1)),
            np.geomspace(res / 20, 2 * span, _S),
            indexing="ij",
        )
        rate = {v: k / n for v, (k, n) in runs.items()}
        falls = rate.get(lo, 1.0) >= rate.get(hi, 0.0)
        sign = -1.0 if falls else 1.0
        log_l = np.zeros_like(m)
        for v, (k, n) in runs.items():
            z = sign * (v - m) / s
            log_l += -k * np.logaddexp(0.0, -z) - (n - k) * np.logaddexp(0.0, z)
        w = np.exp(log_l - log_l.max())
        return cls(m, s, w / w.sum(), falls, lo, hi, res)

    def values(self, level: float) -> np.ndarray:
        """v_L at every grid point."""
        logit = math.log(level / (1 - level))
        return self.m - self.s * logit if self.falls else self.m + self.s * logit

    def quantiles(self, level: float, q: Sequence[float]) -> list[float]:
        v, w = self.values(level).ravel(), self.w.ravel()
        order = np.argsort(v)
        cdf = np.cumsum(w[order])
        return [float(v[order][min(np.searchsorted(cdf, x), len(v) - 1)]) for x in q]

    def median(self, level: float) -> float:
        return self.quantiles(level, [0.5])[0]

    def settled(self, level: float) -> bool:
        lo, hi = self.quantiles(level, [0.025, 0.975])
        return hi - lo <= self.resolution or lo > self.hi or hi < self.lo

    def crossing(self, level: float) -> dict:
        """The crossing of level: its median and 95% interval, or that it lies beyond the
        range (p stays on one side of the level over all of it)."""
        lo, med, hi = self.quantiles(level, [0.025, 0.5, 0.975])
        beyond = "above" if lo > self.hi else "below" if hi < self.lo else None
        return {"level": level, "value": med, "ci95": [lo, hi], "beyond": beyond}


def search_all(
    searches: Sequence[Search], evaluate: Callable[[list[tuple[int, float, int]]], list[int]]
) -> None:
    """Run every search to its end, a batch for all of them at a time: evaluate gets
    (search index, value, runs) requests and gives back the successes of each."""
    while True:
        todo = [(i, v, s.repeats) for i, s in enumerate(searches) for v in s.requests()]
        if not todo:
            return
        for (i, v, n), k in zip(todo, evaluate(todo), strict=True):
            searches[i].record(v, k, n)


def grid_runs(lo: float, hi: float, resolution: float, per_value: int) -> int:
    """The runs of a grid over [lo, hi] at resolution, per_value runs at each value."""
    return (round((hi - lo) / resolution) + 1) * per_value


# --- a campaign's boundary: the points of its other axes, its runs, in worker processes ----


@dataclass(frozen=True)
class Plan:
    """What `dockctl boundary` searches: the axis and its range, the points of the other
    axes (their values by path), and the pool of draws each point's runs take in turn."""

    axis: str
    lo: float
    hi: float
    resolution: float
    points: list[dict[str, object]]
    pool: Campaign  # the campaign's base and draws (no sweep): run j is its case j


def pool_of(c: Campaign, runs: int) -> Campaign:
    """The campaign's draws as a pool of independent runs: its Monte-Carlo parameters drawn
    pseudo-randomly (any first k of them a sample), runs of them, and no sweep."""
    params = c.monte_carlo.params if c.monte_carlo else {}
    mc = MonteCarlo(cases=runs, sampler="random", params=params)
    return c.model_copy(update={"sweep": {}, "monte_carlo": mc, "analysis": Analysis()})


class Runner:
    """Runs of the plan's points (search.runs): a run is (point, value), taking the point's next
    draw."""

    def __init__(self, plan: Plan, runs: Runs):
        self.plan, self.cases, self.runs = plan, Cases(plan.pool), runs
        self.next = [0] * len(plan.points)

    def __call__(self, todo: list[tuple[int, float, int]]) -> list[int]:
        work, sizes = [], []
        for i, v, n in todo:
            js = range(self.next[i], self.next[i] + n)
            self.next[i] += n
            change = {**self.plan.points[i], self.plan.axis: v}
            work += [
                (with_overrides(self.cases.scenario(self.cases[j]), change), self.cases.seed(j))
                for j in js
            ]
            sizes.append(n)
        flat = [ok for ok, _ in self.runs(work)]
        out, at = [], 0
        for n in sizes:
            out.append(sum(flat[at : at + n]))
            at += n
        return out
