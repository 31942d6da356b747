"""A campaign's Monte-Carlo draws: each parameter's values for every case, as arrays, from
its distribution through a sampler's unit numbers (campaign.cases gives case i its draw
i % draws)."""

from __future__ import annotations

import warnings
from typing import Any, get_args

import numpy as np

from dockctl.campaign.models import MonteCarlo, Normal, TruncNormal, Uniform
from dockctl.campaign.paths import SCENARIO_LEAVES
from dockctl.campaign.quantiles import norm_ppf, truncnorm_ppf

_SAMPLER_KEY = (1 << 32,)  # spawn key of the sampler's stream, apart from the cases' (i,)


class DrawError(ValueError):
    """A distribution whose draws are not numbers (mean 1e300 with std 1e-300, ...)."""

    def __init__(self, path: str, message: str):
        self.path, self.message = path, message
        super().__init__(f"{path}: {message}")


class Picked:
    """A parameter's draws from a set: the values and, per case, which one (as an array)."""

    def __init__(self, values: list[Any], which: np.ndarray):
        self.values, self.which = values, which

    def __len__(self) -> int:
        return len(self.which)

    def __getitem__(self, j: int) -> Any:
        return self.values[self.which[j]]


class Crossed:
    """A parameter's draws on Saltelli's design, made where they are asked for (the design of
    a hundred parameters and half a million cases is 600 MB a process): its N base draws of A
    and of B, and for draw k, in block k // R of R = D + 2 rows (2D + 2 with second order),
    row r = k % R takes A's or B's as SALib's design crosses them: A, then AB_i (B's in column
    i), then BA_i (A's in column i), then B."""

    def __init__(self, a: np.ndarray | Picked, b: np.ndarray | Picked, col: int, d: int, both):
        self.a, self.b, self.col, self.d, self.second = a, b, col, d, both
        self.rows = 2 * d + 2 if both else d + 2

    def __len__(self) -> int:
        return len(self.a) * self.rows

    def from_b(self, k: np.ndarray) -> np.ndarray:
        """Whether draws k are B's (else A's)."""
        r = k % self.rows
        ab = r == 1 + self.col
        ba = (r > self.d) & (r <= 2 * self.d) & (r != self.d + 1 + self.col) & self.second
        return ab | ba | (r == self.rows - 1)

    def take(self, j: list[int]) -> list[Any]:
        k = np.asarray(j, dtype=np.int64)
        i, b = k // self.rows, self.from_b(k)
        if isinstance(self.a, Picked):
            which = np.where(b, self.b.which[i], self.a.which[i])
            return [self.a.values[w] for w in which.tolist()]
        return np.where(b, self.b[i], self.a[i]).tolist()

    def __getitem__(self, j: Any) -> Any:
        """Draws j (an index, or an array of them), as numpy's."""
        picked = np.asarray(self.take(np.atleast_1d(j).tolist()))
        return picked if np.ndim(j) else picked[0]

    def __array__(self, dtype: Any = None, copy: Any = None) -> np.ndarray:
        return np.asarray(self.take(list(range(len(self)))), dtype=dtype)


Draws = np.ndarray | Picked | Crossed  # one parameter's draws: numbers, picks, or crossed


def draws(mc: MonteCarlo, seed: int) -> dict[str, Draws]:
    """Every Monte-Carlo draw, per path: mc.draws values each, as arrays (a million cases
    of ten parameters are 80 MB, not the 350 MB of Python floats)."""
    if not mc.params:
        return {}
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=_SAMPLER_KEY))
    d = len(mc.params)
    if mc.sampler == "saltelli":
        return saltelli_draws(mc, rng)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Sobol balance warning for non-powers of two
        if mc.sampler == "sobol":
            u = _qmc().Sobol(d, scramble=True, rng=rng).random(mc.cases)
        elif mc.sampler == "lhs":
            u = latin_hypercube(rng, mc.cases, d)
        else:
            u = rng.random((mc.cases, d))
    with warnings.catch_warnings(), np.errstate(all="ignore"):  # overflow: checked by value
        warnings.simplefilter("ignore")
        params = enumerate(mc.params.items())
        return {path: drawn_values(path, dist, u[:, j]) for j, (path, dist) in params}


def latin_hypercube(rng: np.random.Generator, n: int, d: int) -> np.ndarray:
    """n points of a d-dimensional Latin hypercube: each column's points one in each of n
    equal strata, at a uniform place within it, the strata in random order. It is
    scipy.stats.qmc.LatinHypercube(d, rng=rng).random(n) (the same draws from rng in the
    same order, from a child of rng as its engine spawns one: the same bits,
    tests/test_campaign.py), without the 1.3 s that importing scipy.stats costs each
    process that draws."""
    rng = rng.spawn(1)[0]
    within = rng.uniform(size=(n, d))
    strata = np.tile(np.arange(1, n + 1), (d, 1))
    for i in range(d):
        rng.shuffle(strata[i, :])
    return (strata.T - within) / n


def _qmc() -> Any:
    """scipy.stats.qmc, imported where a sampler needs it: scipy.stats takes 1.3 s to load."""
    from scipy.stats import qmc

    return qmc


def saltelli_draws(mc: MonteCarlo, rng: np.random.Generator) -> dict[str, Draws]:
    """Saltelli's design as SALib.sample.sobol draws it in the unit cube (its base samples, N
    points of a scrambled Sobol sequence in 2D dimensions: A the first D, B the others), each
    parameter's A and B mapped through its distribution's inverse CDF, crossed where a case's
    draw is asked for (Crossed; the same numbers, tests/test_sobol.py)."""
    d = len(mc.params)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        base = _qmc().Sobol(d=2 * d, scramble=True, seed=rng).random(mc.cases)
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        return {
            path: Crossed(
                drawn_values(path, dist, base[:, j]),
                drawn_values(path, dist, base[:, d + j]),
                j,
                d,
                mc.second_order,
            )
            for j, (path, dist) in enumerate(mc.params.items())
        }


EXTREMES = np.array([0.0, 1e-6, 0.5, 1 - 1e-6, 1.0])  # clipped to 1e-12 and 1 - 1e-12


def draws_problem(mc: MonteCarlo) -> DrawError | None:
    """Whether a distribution's draws can fail to be finite numbers, without drawing them:
    each draw is its inverse CDF at a uniform number clipped into [1e-12, 1 - 1e-12], which
    never falls as the number grows, so that the extremes bound every draw."""
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        for path, dist in mc.params.items():
            try:
                drawn_values(path, dist, EXTREMES)
            except DrawError as exc:
                return exc
    return None


def drawn_values(path: str, dist: Any, u: np.ndarray) -> Draws:
    """One parameter's draws from its uniform numbers u, clipped to the field's bounds."""
    uj = np.clip(u, 1e-12, 1 - 1e-12)
    if isinstance(dist, Uniform):
        vals = dist.low + uj * (dist.high - dist.low)
    elif isinstance(dist, Normal):
        vals = norm_ppf(uj, dist.mean, dist.std)
    elif isinstance(dist, TruncNormal):
        a, b = (dist.low - dist.mean) / dist.std, (dist.high - dist.mean) / dist.std
        vals = truncnorm_ppf(uj, a, b, dist.mean, dist.std)
        vals = np.clip(vals, dist.low, dist.high)
    else:
        w = np.ones(len(dist.values)) if dist.weights is None else np.array(dist.weights)
        edges = np.cumsum(w / w.sum())
        idx = np.minimum(np.searchsorted(edges, uj, side="right"), len(dist.values) - 1)
        return Picked(list(dist.values), idx)
    bad = ~np.isfinite(vals)
    if bad.any():
        raise DrawError(
            path,
            f"draws are not finite numbers (the first: {vals[bad][0]}); the distribution "
            "is beyond floating point",
        )
    leaf = SCENARIO_LEAVES[path]
    vals = _clip_to(vals, leaf.bounds)
    if int in get_args(leaf.annotation) or leaf.annotation is int:
        return np.round(vals).astype(np.int64)
    return np.asarray(vals, dtype=np.float64)


def scalar(v: Any) -> Any:
    """A drawn number as Python's (float or int), any other value as it is."""
    return v.item() if isinstance(v, np.generic) else v


def taken(d: Draws, j: list[int]) -> list[Any]:
    """A parameter's draws j, as Python's numbers (or the values picked)."""
    if isinstance(d, Crossed):
        return d.take(j)
    if isinstance(d, Picked):
        return [d.values[w] for w in d.which[j].tolist()]
    return d[j].tolist()


def _clip_to(vals: np.ndarray, bounds: tuple) -> np.ndarray:
    """Keep draws inside a field's bounds (open bounds: the nearest float inside)."""
    lo, hi, lo_open, hi_open = bounds
    if lo is not None:
        vals = np.maximum(vals, np.nextafter(lo, np.inf) if lo_open else lo)
    if hi is not None:
        vals = np.minimum(vals, np.nextafter(hi, -np.inf) if hi_open else hi)
    return vals
