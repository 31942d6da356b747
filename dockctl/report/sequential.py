"""Campaigns that stop when the answer is known (monte_carlo.until): an always-valid
interval for the success rate, looked at after every case (docs/guide/campaigns.md, "Stopping
when the answer is known").

A Wilson interval holds for a number of cases fixed in advance; looking at it as cases come
in and stopping when it says enough is optional stopping, and it then covers far less than
it says. A confidence sequence covers the true rate at every number of cases at once, so a
campaign may stop at any of them. The one here is the method of mixtures for Bernoulli
outcomes (Robbins 1970; Howard, Ramdas, McAuliffe and Sekhon 2021, Ann. Statist. 49(2),
sec. 3): for a rate m, with S successes and F failures in n cases,

    M_n(m) = (1 / w) int_{m}^{m + w} q^S (1 - q)^F dq / (m^S (1 - m)^F)

is the likelihood ratio of m against the rates above it (uniform over a width w), a
nonnegative martingale when the rate is m; so is the mean of two of them, which is used:
w = 1 - m (every rate above m) and w = min(m, 1 - m) (the rates as close to m as m is to
the nearer end, which near a rate of 0.99 answers in far fewer cases). By Ville's inequality it
ever reaches 1/alpha with probability at most alpha, so {m : M_n(m) < 1/alpha} misses the
true rate at some n with probability at most alpha: its lower end is an always-valid lower
bound. The rates below m, by symmetry, give the upper bound.

"Is the success rate above x?" (success_rate_above) is answered yes when M_n(x) reaches
1/alpha and no when its mirror (the rates below x) does: either wrong answer has
probability at most alpha, however long the campaign runs. ci_halfwidth stops when the
two-sided sequence (each bound at alpha / 2) is that narrow.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from dockctl.campaign import Until

BISECTIONS = 60  # halvings of [0, 1] for a bound: below 1e-15


def log_evidence(s: np.ndarray, f: np.ndarray, m: np.ndarray | float) -> np.ndarray:
    """log M_n(m) against the rates above m, for successes s and failures f (arrays): the
    mean of the mixtures over the rates within min(m, 1 - m) above m and over all of them."""
    s, f, m = np.broadcast_arrays(np.asarray(s, float), np.asarray(f, float), m)
    near = _log_mixture(s, f, m, np.minimum(m, 1.0 - m))
    far = _log_mixture(s, f, m, 1.0 - m)
    return np.logaddexp(near, far) - np.log(2.0)


def _log_mixture(s: np.ndarray, f: np.ndarray, m: np.ndarray, w: np.ndarray) -> np.ndarray:
    """log of the likelihood ratio, averaged over the rates in [m, m + w], against m."""
    from scipy.special import betainc, betaln  # a fifth of a second: only where asked

    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        mass = betainc(s + 1, f + 1, m + w) - betainc(s + 1, f + 1, m)
        log_lik_m = s * np.log(m) + f * np.log1p(-m)
        out = betaln(s + 1, f + 1) + np.log(mass) - np.log(w) - log_lik_m
        # where the data lie far above the range the mass underflows; the likelihood then
        # rises over the range, so its upper half holds at least half the range's width
        # times the likelihood at its middle: a lower bound of the evidence
        mid = m + w / 2
        floor = np.log(0.5) + s * np.log(mid) + f * np.log1p(-mid) - log_lik_m
        out = np.where((s / np.maximum(s + f, 1) > m + w) & ~(mass > 0), floor, out)
    return np.where(np.isnan(out), -np.inf, out)


def lower_bound(s: np.ndarray, f: np.ndarray, alpha: float) -> np.ndarray:
    """The always-valid lower bound at level alpha: the least m that M_n(m) does not reject."""
    s, f = np.broadcast_arrays(np.asarray(s, float), np.asarray(f, float))
    lo, hi = np.zeros(s.shape), s / np.maximum(s + f, 1)  # the rate observed is never rejected
    threshold = np.log(1 / alpha)
    for _ in range(BISECTIONS):
        mid = (lo + hi) / 2
        rejected = log_evidence(s, f, np.clip(mid, 1e-300, 1 - 1e-16)) >= threshold
        lo, hi = np.where(rejected, mid, lo), np.where(rejected, hi, mid)
    return np.where(s > 0, hi, 0.0)


def upper_bound(s: np.ndarray, f: np.ndarray, alpha: float) -> np.ndarray:
    """The always-valid upper bound at level alpha (the lower bound of the failure rate)."""
    return 1.0 - lower_bound(f, s, alpha)


def interval(s: int, f: int, confidence: float) -> tuple[float, float]:
    """The two-sided always-valid interval at confidence (each bound at half the rest)."""
    alpha = (1 - confidence) / 2
    return float(lower_bound(s, f, alpha)), float(upper_bound(s, f, alpha))


def answered(success: np.ndarray, until: Until, s0: int = 0, n0: int = 0) -> int | None:
    """The number of cases at which until's question is first answered, looking after each
    case of success (the outcomes of cases n0 + 1, n0 + 2, ... in case order, after s0
    successes in the first n0), or None if it is not answered within them."""
    n = n0 + np.arange(1, len(success) + 1)
    s = s0 + np.cumsum(success, dtype=np.int64)
    f = n - s
    alpha = 1 - until.confidence
    if until.success_rate_above is not None:
        x, threshold = until.success_rate_above, np.log(1 / alpha)
        yes = log_evidence(s, f, x) >= threshold
        no = log_evidence(f, s, 1 - x) >= threshold
        hit = yes | no
    else:
        lo, hi = lower_bound(s, f, alpha / 2), upper_bound(s, f, alpha / 2)
        hit = (hi - lo) / 2 <= until.ci_halfwidth
    first = np.flatnonzero(hit)
    return int(n[first[0]]) if len(first) else None


def verdict(success: np.ndarray, until: Until, max_cases: int) -> dict[str, Any]:
    """What a run of until says of its cases (in case order, from the first): the rule, the
    cases it took, its answer and the always-valid interval it reports."""
    n, s = len(success), int(np.count_nonzero(success))
    f, alpha = n - s, 1 - until.confidence
    stop = answered(success, until) if n else None
    out: dict[str, Any] = {"rule": rule_text(until), "confidence": until.confidence}
    out |= {"cases": n, "max_cases": max_cases, "answered": stop is not None and stop == n}
    if until.success_rate_above is not None:
        x = until.success_rate_above
        yes = bool(n) and float(log_evidence(s, f, x)) >= np.log(1 / alpha)
        out["answer"] = ("above" if yes else "not above") if out["answered"] else "not answered"
        out["lower_bound"] = float(lower_bound(s, f, alpha)) if n else 0.0
        out["upper_bound"] = float(upper_bound(s, f, alpha)) if n else 1.0
    else:
        lo, hi = interval(s, f, until.confidence) if n else (0.0, 1.0)
        out["answer"] = "narrow enough" if out["answered"] else "not answered"
        out["lower_bound"], out["upper_bound"] = lo, hi
    return out


def rule_text(until: Until) -> str:
    if until.success_rate_above is not None:
        return f"success rate above {until.success_rate_above:g}"
    return f"{until.confidence:.0%} interval half-width at most {until.ci_halfwidth:g}"


def lines(v: dict[str, Any]) -> list[str]:
    """The verdict as the terminal and summary.md say it."""
    conf = f"{v['confidence']:.0%}"
    lo, hi = v["lower_bound"], v["upper_bound"]
    if v["answer"] == "above":
        said = f"yes, after {v['cases']:,} cases: at least {lo:.5f}"
    elif v["answer"] == "not above":
        said = f"no, after {v['cases']:,} cases: at most {hi:.5f}"
    elif v["answer"] == "narrow enough":
        said = f"after {v['cases']:,} cases: {lo:.4f} - {hi:.4f}"
    else:
        said = f"not answered within {v['cases']:,} of at most {v['max_cases']:,} cases"
        said += f" ({lo:.4f} - {hi:.4f})"
    return [
        f"until {v['rule']} ({conf} confidence): {said}",
        f"  the always-valid {conf} bounds of a confidence sequence: this run stopped by its "
        "rule, where a Wilson interval would not hold",
    ]
