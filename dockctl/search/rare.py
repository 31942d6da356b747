"""Failure rates too small to sample (`dockctl estimate`): subset simulation (Au and Beck, 2001)
on the least margin g (model.md sec. 7.2; a case fails exactly when g < 0), and plain
Monte-Carlo to compare.

The campaign's drawn parameters are functions of independent standard normal numbers z (a
parameter's value is its distribution's inverse CDF at Phi(z_k), as every campaign draws it),
and each sample carries its own noise seed. Level 0 is N samples of z. Each level then keeps
the p0 N samples of the lowest g, whose largest g is the level's threshold b, and grows each
into a Markov chain of 1 / p0 states that stay below b, by adaptive conditional sampling
(Papaioannou et al., 2015): a step proposes either z' = sqrt(1 - sigma^2) z + sigma xi, which
keeps z standard normal, with sigma_k = min(1, lambda sigma_hat_k) from the spread of the
level's seeds and lambda adapted over the steps towards an acceptance of 0.44, or (three steps
in ten) a fresh noise seed, a draw from the noise's own distribution; the state moves when its
g is still below b.

The fresh seeds let the chains sample the noise as well: a chain that kept its seed would
leave a level's samples only the noise of its p0 N seeds, fewer distinct draws at each level,
and where noise makes the failure the estimate would spread more than its coefficient of
variation says. On planes of 17 dimensions at 1e-4 (in two of the normals, or in one and
the noise), the estimate's spread over 200 searches against the coefficient of variation
it stated: 0.39 and 0.43 against 0.32 and 0.31 (the modified Metropolis algorithm, every z_k
moved from N(z_k, 1) and the seed half the time: 0.45 and 0.60 against 0.32 and 0.38).

When a level's threshold reaches 0, P(F) = p0^m P(g < 0 | level m). Its coefficient of
variation is Au and Beck's: the sum over the levels of (1 - p) / (N p) (1 + gamma), gamma from
the correlation of each chain's states. The interval is the lognormal one of that coefficient.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from dockctl.report.metrics import wilson_interval

SAMPLES = 1000  # N, samples a level
P0 = 0.1  # the share of a level that seeds the next
FRESH_SEED = 0.3  # the share of a chain's steps that propose fresh noise (the rest move z)
LAMBDA_0 = 0.6  # adaptive conditional sampling: lambda's first value
ACCEPT = 0.44  # and the acceptance it is adapted towards
SPREAD = 2.0  # importance sampling: the spread of the samples' normal score towards the failures
# importance sampling's failures "effective" (Kish's (sum w)^2 / sum w^2) below which its
# interval is said to be untrustworthy: noise-free planes give 30 or more in 299 searches of
# 300, planes where noise makes half the margin fewer in 295 (bench/bench_coverage.py's)
EFFECTIVE_FAILURES = 30
MAX_LEVELS = 12  # levels at most: a search that has found no failure by then stops
Margins = Callable[[np.ndarray, np.ndarray], np.ndarray]  # (z (n, D), seeds (n,)) -> g (n,)


@dataclass(frozen=True)
class Level:
    threshold: float | None  # b: this level's samples all have g <= b (None: level 0)
    conditional: float  # P(g <= next threshold | this level)
    cv: float  # this level's coefficient of variation
    runs: int


def subset_simulation(
    g: Margins, dims: int, seeds: Callable[[int], np.ndarray], rng: np.random.Generator,
    n: int = SAMPLES, p0: float = P0,
) -> dict:  # fmt: skip
    """P(g < 0) by subset simulation; seeds(k) gives k fresh noise seeds."""
    nc = int(round(p0 * n))
    if nc < 1 or n % nc:
        raise ValueError(f"{n} samples a level with p0 {p0}: p0 N must divide N")
    z = rng.standard_normal((n, dims))
    s = seeds(n)
    y = g(z, s)
    levels: list[Level] = []
    chains = None  # (nc, n // nc) sample indices of each chain, in order
    threshold, runs = None, n
    while True:
        order = np.argsort(y, kind="stable")
        b = 0.5 * (y[order[nc - 1]] + y[order[nc]])
        # a margin no level can split (to its sixth digit): the search would go no further
        plateau = threshold is not None and b >= threshold - 1e-6 * abs(threshold)
        last = b <= 0 or plateau or len(levels) + 1 >= MAX_LEVELS
        hit = y < 0 if last else y <= b
        p = float(hit.mean()) if last else nc / n
        cv = math.sqrt((1 - p) / (n * p) * (1 + _gamma(hit, chains, p))) if p > 0 else math.inf
        levels.append(Level(threshold, p, cv, runs))
        b = float(b)
        if last:
            break
        threshold = b
        keep = order[:nc]
        z, s, y, chains, runs = _chains(g, seeds, z[keep], s[keep], y[keep], b, n // nc, rng)
    probability = math.prod(lv.conditional for lv in levels)
    cv = math.sqrt(sum(lv.cv**2 for lv in levels))
    doc = _result(probability, cv, levels, stopped=None if b <= 0 else float(b))
    region = hit if hit.any() else y <= b  # none failed: the lowest margins
    return {**doc, "failure_region": z[region].mean(axis=0).tolist()}  # the failures' mean z


def _chains(g: Margins, seeds, z, s, y, b: float, length: int, rng) -> tuple:
    """From each seed a chain of length states below b (the seed first), all chains a step
    at a time (adaptive conditional sampling); the states in chain-major order, their chain
    layout and the runs they took."""
    scale = np.maximum(z.std(axis=0), 1e-3)  # sigma_hat of each z_k among the seeds
    lam = LAMBDA_0
    states, runs = [(z, s, y)], 0
    for k in range(1, length):
        z, s, y = states[-1]
        sigma = np.minimum(1.0, lam * scale)
        fresh = rng.random(len(s)) < FRESH_SEED
        moved = rng.standard_normal(z.shape) * sigma + np.sqrt(1 - sigma**2) * z
        cand = np.where(fresh[:, None], z, moved)
        cand_s = s.copy()
        cand_s[fresh] = seeds(int(fresh.sum()))
        cand_y = g(cand, cand_s)
        runs += len(s)
        ok = cand_y <= b
        if not fresh.all():  # lambda towards ACCEPT among the moves of z
            lam *= math.exp((ok[~fresh].mean() - ACCEPT) / math.sqrt(k))
        states.append(
            (np.where(ok[:, None], cand, z), np.where(ok, cand_s, s), np.where(ok, cand_y, y))
        )
    nc = len(y)
    zz, ss, yy = (np.stack(part, axis=1) for part in zip(*states, strict=True))  # chain-major
    return (
        zz.reshape(nc * length, -1),
        ss.reshape(-1),
        yy.reshape(-1),
        np.arange(nc * length).reshape(nc, length),
        runs,
    )


def _gamma(hit: np.ndarray, chains: np.ndarray | None, p: float) -> float:
    """Au and Beck's gamma: the correlation of the indicator along each level's chains
    (0 for level 0's independent samples)."""
    if chains is None or p in (0.0, 1.0):
        return 0.0
    ind = hit[chains].astype(float)  # (nc, ns)
    nc, ns = ind.shape
    r0 = p * (1 - p)
    gamma = 0.0
    for tau in range(1, ns):
        r = (ind[:, : ns - tau] * ind[:, tau:]).sum() / (nc * (ns - tau)) - p * p
        gamma += 2 * (1 - tau / ns) * r / r0
    return max(gamma, 0.0)


def _interval(p: float, cv: float) -> list[float | None]:
    """The 95% interval of an unbiased estimate p with coefficient of variation cv, taken as
    lognormal: log p_hat - log P is normal with variance s^2 = log(1 + cv^2) and mean
    -s^2 / 2, so the interval is centred s^2 / 2 above log p_hat (the estimate's median lies
    below its mean; centred on p_hat, the interval held the truth in 86% of subset
    simulations at 1e-6 where noise makes half the margin, 89.5% so; bench/bench_coverage.py).
    No upper end without a failure seen or a finite cv."""
    if not (p > 0 and math.isfinite(cv)):
        return [0.0, None]
    spread = math.sqrt(math.log(1 + cv * cv))
    centre = p * math.exp(spread * spread / 2)
    return [centre * math.exp(-1.96 * spread), centre * math.exp(1.96 * spread)]


def _result(probability: float, cv: float, levels: list[Level], stopped: float | None) -> dict:
    """The search's result. Its interval takes Au and Beck's bound for levels fully correlated
    with each other (the sum of the levels' coefficients of variation rather than cv, their
    root sum of squares): a level's seeds are the last level's chains, and cv's interval,
    centred on the estimate, held the truth in 84% of searches at 1e-6
    (bench/bench_coverage.py); the bound's, centred as _interval centres it, in 98.5% (89.5%
    where noise makes half the margin)."""
    runs = sum(lv.runs for lv in levels)
    bound = sum(lv.cv for lv in levels)
    return {
        "method": "subset",
        "probability": probability,
        "ci95": _interval(probability, bound),
        "cv": _finite(cv),
        "runs": runs,
        "levels": [{**vars(lv), "cv": _finite(lv.cv)} for lv in levels],
        # the threshold where the search stopped short of 0 (MAX_LEVELS, or a margin it could
        # not split), having found no failure or too few to trust: None when it reached 0
        "stopped_at": stopped,
        "brute_force_runs": brute_force_runs(probability, cv),
        "cv_bound": _finite(bound),
    }


def _finite(x: float) -> float | None:
    """JSON has no infinity: an unbounded coefficient of variation is None."""
    return x if math.isfinite(x) else None


def brute_force_runs(p: float, cv: float) -> int | None:
    """Plain Monte-Carlo runs for the same coefficient of variation: (1 - p) / (p cv^2)."""
    if not (0 < p < 1) or not (0 < cv < math.inf):
        return None
    return math.ceil((1 - p) / (p * cv * cv))


def importance_sampling(
    g: Margins, dims: int, seeds: Callable[[int], np.ndarray], rng: np.random.Generator,
    n: int = SAMPLES, p0: float = P0,
) -> dict:  # fmt: skip
    """P(g < 0) by importance sampling with fresh noise around mu, the failures' mean z as a
    subset simulation finds them (the cross-entropy method's optimal mean shift, E[z | F]).

    Along u = mu / |mu| the samples' normal score t is drawn from N(|mu|, SPREAD^2), across
    it from N(0, 1) as before; w = phi(t) SPREAD / phi((t - |mu|) / SPREAD), P = mean(w 1[g <
    0]) over n samples. The spread keeps failures that lie short of mu, where noise makes
    them, from weights that one sample's luck would make the estimate of. Its coefficient of
    variation is that of a mean of independent samples."""
    search = subset_simulation(g, dims, seeds, rng, n, p0)
    mu = np.array(search.pop("failure_region"))
    m = float(np.linalg.norm(mu))
    u = mu / m if m > 0 else np.eye(dims)[0]
    z = rng.standard_normal((n, dims))
    t = m + SPREAD * (z @ u)
    z += np.outer(t - z @ u, u)
    failed = g(z, seeds(n)) < 0
    logw = _log_phi(t) - _log_phi((t - m) / SPREAD) + math.log(SPREAD)
    w = np.where(failed, np.exp(logw), 0.0)
    p = float(w.mean())
    cv = float(w.std(ddof=1) / (math.sqrt(n) * p)) if failed.sum() > 1 else math.inf
    effective = float(w.sum() ** 2 / (w * w).sum()) if failed.any() else 0.0
    return {
        "method": "importance",
        "probability": p,
        "ci95": _interval(p, cv),
        "cv": _finite(cv),
        "runs": search["runs"] + n,
        "failure_region": mu.tolist(),  # the shift
        "failed": int(failed.sum()),  # of the n samples
        # Kish's effective number of them: few where weights spread (noise makes failures
        # short of the shift), when cv understates the spread and the interval is too narrow
        "failures_effective": effective,
        "brute_force_runs": brute_force_runs(p, cv),
        "subset": search,
    }


def pooled(docs: list[dict]) -> dict:
    """R independent estimates as one: their mean, its 95% interval from their spread
    (Student's t, R - 1 degrees of freedom), which holds however well each search's own
    coefficient of variation does (noise and all), and the runs of all."""
    from scipy import stats

    p = np.array([d["probability"] for d in docs])
    m, r = float(p.mean()), len(p)
    sd = float(p.std(ddof=1))
    half = float(stats.t.ppf(0.975, r - 1)) * sd / math.sqrt(r)
    cv = sd / (math.sqrt(r) * m) if m > 0 else math.inf
    return {
        "method": docs[0]["method"],
        "probability": m,
        "ci95": [max(0.0, m - half), m + half] if m > 0 else [0.0, None],
        "cv": _finite(cv),
        "runs": sum(d["runs"] for d in docs),
        "brute_force_runs": brute_force_runs(m, cv),
        "repeats": docs,
    }


def _log_phi(x: np.ndarray) -> np.ndarray:
    return -0.5 * x * x - 0.5 * math.log(2 * math.pi)


def monte_carlo(g: Margins, dims: int, seeds: Callable[[int], np.ndarray], rng, n: int) -> dict:
    """P(g < 0) from n independent samples, with its Wilson interval."""
    y = g(rng.standard_normal((n, dims)), seeds(n))
    k = int((y < 0).sum())
    lo, hi = wilson_interval(k, n)
    p = k / n
    return {
        "method": "monte-carlo",
        "probability": p,
        "ci95": [lo, hi],
        "cv": math.sqrt((1 - p) / (n * p)) if k else None,
        "runs": n,
        "failed": k,
    }
