"""The inverse CDFs (quantile functions) the Monte-Carlo draws map their unit numbers through:
the normal's and the truncated normal's, computed as scipy.stats computes them (its
`norm.ppf` and `truncnorm.ppf`, in log space for the tails) but from scipy.special alone: the
same bits (tests/test_campaign.py compares them), without importing scipy.stats, which takes
1.3 s and 70 MB, in the process that validates a campaign's draws."""

from __future__ import annotations

import numpy as np


def _sc():
    """scipy.special, imported when a campaign first draws from a normal (a fifth of a
    second a process that draws none need not spend)."""
    from scipy import special

    return special


def norm_ppf(q: np.ndarray, loc: float, scale: float) -> np.ndarray:
    """The N(loc, scale^2) quantiles of q (NaN outside (0, 1) or for a scale <= 0)."""
    sc = _sc()
    out = np.full(np.shape(q), np.nan)
    ok = (q > 0) & (q < 1)
    if scale > 0 and loc == loc:
        out[ok] = sc.ndtri(q[ok]) * scale + loc
    return out


def truncnorm_ppf(q: np.ndarray, a: float, b: float, loc: float, scale: float) -> np.ndarray:
    """The quantiles of q of N(loc, scale^2) truncated to [a, b] standard deviations of loc
    (NaN outside (0, 1), unless a < b and scale > 0): from the nearer tail, in log space."""
    sc = _sc()
    out = np.full(np.shape(q), np.nan)
    ok = (q > 0) & (q < 1)
    if not (a < b and scale > 0 and loc == loc):
        return out
    p, a_, b_ = np.broadcast_arrays(q[ok], a, b)
    mass = _log_gauss_mass(a_, b_)
    if a < 0:
        x = sc.ndtri_exp(_log_sum(sc.log_ndtr(a_), np.log(p) + mass))
    else:
        x = -sc.ndtri_exp(_log_sum(sc.log_ndtr(-b_), np.log1p(-p) + mass))
    out[ok] = x * scale + loc
    return out


def _log_sum(log_p: np.ndarray, log_q: np.ndarray) -> np.ndarray:
    sc = _sc()
    return sc.logsumexp([log_p, log_q], axis=0)


def _log_gauss_mass(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """log of the standard normal's mass in [a, b]: in the left tail (the right one by
    symmetry), or as 1 less the two tails' around the centre."""
    sc = _sc()
    left, right = b <= 0, a > 0
    centre = ~(left | right)
    out = np.full_like(a, np.nan, dtype=np.complex128)
    if a[left].size:
        out[left] = _log_diff(sc.log_ndtr(b[left]), sc.log_ndtr(a[left]))
    if a[right].size:
        out[right] = _log_diff(sc.log_ndtr(-a[right]), sc.log_ndtr(-b[right]))
    if a[centre].size:
        out[centre] = sc.log1p(-sc.ndtr(a[centre]) - sc.ndtr(-b[centre]))
    return np.real(out)


def _log_diff(log_p: np.ndarray, log_q: np.ndarray) -> np.ndarray:
    sc = _sc()
    return sc.logsumexp([log_p, log_q + np.pi * 1j], axis=0)
