"""The statistics of comparing two sets of cases (`dockctl compare`): paired by case, when both
flew the same draws with the same noise (common random numbers), or as two samples.

- Success, paired: the exact McNemar test, the binomial test of the discordant pairs (the
  cases that only one side docked) against 1/2; two samples: Fisher's exact test.
- The difference of the success rates, B - A, with Newcombe's hybrid score interval (his
  method 10, 1998): from each rate's Wilson interval, and for pairs the phi correlation of
  the two outcomes (0 for two samples).
- A metric's difference, B - A: the mean of the paired differences, or the difference of the
  two means, with a percentile bootstrap interval (seeded: the same numbers every time).
"""

from __future__ import annotations

import math

import numpy as np

from dockctl.report.metrics import wilson_interval

BOOTSTRAP = 2000  # resamples of a bootstrap interval
BOOTSTRAP_SEED = 20  # the resamples' seed: a comparison gives the same interval each time
NORMAL_FROM = 100_000  # values from which a mean's interval is the normal one (CLT): the
# bootstrap's would cost 2000 resamples of them and agree to a fraction of its width


def mcnemar_exact(only_a: int, only_b: int) -> float:
    """Two-sided p-value of the exact McNemar test: only_a cases succeeded under A alone,
    only_b under B alone (1 when no case differs)."""
    from scipy.stats import binomtest

    n = only_a + only_b
    return 1.0 if n == 0 else float(binomtest(only_b, n, 0.5).pvalue)


def fisher_exact(k_a: int, n_a: int, k_b: int, n_b: int) -> float:
    """Two-sided p-value of Fisher's exact test of k_a successes in n_a against k_b in n_b."""
    from scipy.stats import fisher_exact as fisher

    return float(fisher([[k_a, n_a - k_a], [k_b, n_b - k_b]]).pvalue)


def rate_difference(
    k_a: int, n_a: int, k_b: int, n_b: int, phi: float = 0.0
) -> tuple[float, tuple[float, float]]:
    """k_b / n_b - k_a / n_a with its 95% interval (Newcombe's method 10): phi is the
    correlation of paired outcomes, 0 for two samples."""
    p_a, p_b = k_a / n_a, k_b / n_b
    lo_a, hi_a = wilson_interval(k_a, n_a)
    lo_b, hi_b = wilson_interval(k_b, n_b)
    d = p_b - p_a
    below = (p_b - lo_b) ** 2 - 2 * phi * (p_b - lo_b) * (hi_a - p_a) + (hi_a - p_a) ** 2
    above = (hi_b - p_b) ** 2 - 2 * phi * (hi_b - p_b) * (p_a - lo_a) + (p_a - lo_a) ** 2
    return d, (d - math.sqrt(max(below, 0.0)), d + math.sqrt(max(above, 0.0)))


def phi(both: int, only_a: int, only_b: int, neither: int) -> float:
    """The phi correlation of paired successes (0 when a side's outcomes are all alike, as
    Newcombe sets it)."""
    den = (both + only_a) * (only_b + neither) * (both + only_b) * (only_a + neither)
    return 0.0 if den == 0 else (both * neither - only_a * only_b) / math.sqrt(den)


def paired_difference(a: np.ndarray, b: np.ndarray) -> dict[str, float | int | None]:
    """The mean of b - a over pairs (a[i], b[i]), its 95% bootstrap interval, the median."""
    d = b - a
    if not len(d):
        return {"pairs": 0, "mean": None, "ci95": None, "median": None}
    lo, hi = mean_interval(d)
    return {
        "pairs": len(d),
        "mean": float(d.mean()),
        "ci95": (lo, hi),
        "median": float(np.median(d)),
    }


def sample_difference(a: np.ndarray, b: np.ndarray) -> dict[str, float | int | None]:
    """mean(b) - mean(a) of two samples, its 95% bootstrap interval (each resampled on its
    own) and the Mann-Whitney U test's two-sided p-value."""
    if not len(a) or not len(b):
        return {"cases": (len(a), len(b)), "mean": None, "ci95": None, "p_value": None}
    from scipy.stats import mannwhitneyu

    lo, hi = mean_interval(b, a)
    same = np.all(a == a[0]) and np.all(b == a[0])  # no spread at all: U has nothing to rank
    return {
        "cases": (len(a), len(b)),
        "mean": float(b.mean() - a.mean()),
        "ci95": (float(lo), float(hi)),
        "p_value": 1.0 if same else float(mannwhitneyu(a, b).pvalue),
    }


def mean_interval(x: np.ndarray, minus: np.ndarray | None = None) -> tuple[float, float]:
    """95% interval of mean(x) (less mean(minus), each resampled on its own): percentile
    bootstrap, or the normal interval from NORMAL_FROM values."""
    if min(len(x), len(x) if minus is None else len(minus)) >= NORMAL_FROM:
        var = x.var(ddof=1) / len(x) + (0.0 if minus is None else minus.var(ddof=1) / len(minus))
        centre = x.mean() - (0.0 if minus is None else minus.mean())
        half = 1.959963984540054 * math.sqrt(var)
        return float(centre - half), float(centre + half)
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    means = _resampled_means(x, rng)
    if minus is not None:
        means = means - _resampled_means(minus, rng)
    lo, hi = np.percentile(means, (2.5, 97.5))
    return float(lo), float(hi)


def _resampled_means(x: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """BOOTSTRAP means of x resampled with replacement, a few at a time (bounded memory)."""
    step = max(1, 2_000_000 // len(x))
    return np.concatenate(
        [
            x[rng.integers(0, len(x), (min(step, BOOTSTRAP - s), len(x)))].mean(axis=1)
            for s in range(0, BOOTSTRAP, step)
        ]
    )
