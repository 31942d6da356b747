"""Failure drivers: which drawn parameter explains the failures of a Monte-Carlo campaign.

The measure is the two-sample Kolmogorov-Smirnov distance D between a parameter's values in
the failed and in the successful cases (0: the same distribution, 1: fully separated). For a
parameter drawn from a finite set (choice), D is the total-variation distance between its
value frequencies in the two groups, which is what KS becomes on categories. Two numbers
give its sampling uncertainty:

- ci95: the 95% bootstrap interval of D (cases resampled with replacement);
- chance95: the 95th percentile, under random relabelling of which cases failed, of the
  largest D over all the drawn parameters (Westfall and Young's max-statistic permutation
  test): what the strongest of that many parameters with no effect on the outcome would show
  with this many cases, so that a D above it explains failures at 5% for the whole family,
  not for each parameter (of 37 parameters tested at 5% each, about two would pass by chance);
- p_adjusted: the family-wise adjusted p-value, the share of relabellings whose largest D
  reaches the parameter's own.

With fewer than MIN_GROUP failed (or successful) cases nothing is ranked: no relabelling of
so few cases tells a driver from chance, and the summary says so (drivers_note).

Every resampling uses a fixed seed, so a summary is the same bytes each time it is written.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from dockctl.report.metrics import Columns, param_value, wilson_interval
from dockctl.sim.row import rounded as _num

RESAMPLES = 200
RESAMPLED_CASES = 20_000  # a larger campaign's intervals come from this many of its cases
BLOCK = 25  # resamples computed at a time
BINS = 5  # quantile bins of the failure rate, per numeric parameter
MIN_GROUP = 5  # failed cases, and successful ones, below which the drivers are not ranked


def drivers_note(c: Columns, drawn: list[str]) -> str:
    """Why the drivers are not ranked ("" when they are)."""
    failed = ~c["success"]
    k, n = int(failed.sum()), len(failed)
    if not drawn or k == 0 or k == n:
        return ""  # nothing drawn, or nothing to tell apart: no section
    if min(k, n - k) < MIN_GROUP:
        fewer = f"{k} failed" if k < MIN_GROUP else f"{n - k} successful"
        return (
            f"too few to rank: {fewer} of {n} cases, fewer than {MIN_GROUP}; no relabelling of "
            "so few cases tells a parameter that drives the failures from chance"
        )
    return ""


def failure_drivers(c: Columns, drawn: list[str]) -> list[dict[str, Any]]:
    """Each drawn parameter with its measure, ranked by D (largest first), judged against the
    family-wise chance level; none when every case succeeded or every case failed (nothing to
    tell apart), or when either group has fewer than MIN_GROUP cases (drivers_note)."""
    failed = ~c["success"]
    n = len(failed)
    if not drawn or min(int(failed.sum()), n - int(failed.sum())) < MIN_GROUP:
        return []  # nothing to tell apart, or too few to (drivers_note)
    rng = np.random.default_rng(0)
    # the resamples' cases: all of them, or RESAMPLED_CASES of a larger campaign evenly spaced
    sub = np.linspace(0, n - 1, min(n, RESAMPLED_CASES)).round().astype(np.int64)
    m = len(sub)
    # one set of resamples for every parameter: bootstrap weights (how often each case is
    # drawn) and relabellings (which cases fail, at random, as many as did)
    weights = rng.multinomial(m, np.full(m, 1.0 / m), size=RESAMPLES).astype(np.int32)
    fsub = failed[sub]  # a block of resamples drawn at a time: the same numbers as at once
    relabelled = np.concatenate(
        [fsub[np.argsort(rng.random((BLOCK, m)), axis=1)] for _ in range(0, RESAMPLES, BLOCK)]
    )
    out = []
    for path in drawn:
        kind, values = c.params[path], c[f"param.{path}"]
        if kind in ("float", "int") and len(np.unique(values)) > BINS:
            measure = _numeric(np.asarray(values, float), failed, sub, weights, relabelled)
        else:
            measure = _categorical(values, kind, failed, sub, weights, relabelled)
        out.append({"param": path, **measure})
    _family_wise(out)
    out.sort(key=lambda d: (-d["distance"], d["param"]))
    return out


def _family_wise(out: list[dict[str, Any]]) -> None:
    """Each parameter's chance level and adjusted p-value from the largest D over the family
    in each relabelling (one set of relabellings for all: their dependence is kept)."""
    nulls = [d.pop("null") for d in out]
    largest = np.max([null for _, null in nulls], axis=0)
    level = _num(float(np.percentile(largest, 95)))
    for d, (raw, _) in zip(out, nulls, strict=True):
        d["chance95"] = level
        d["p_adjusted"] = _num(float((1 + np.sum(largest >= raw)) / (1 + len(largest))))


def _numeric(x, failed, sub, weights, relabelled) -> dict[str, Any]:
    d = _ks_of(x, failed)
    order = np.argsort(x[sub], kind="stable")
    xs, fs = x[sub][order], failed[sub][order]
    step_end = np.append(xs[1:] != xs[:-1], True)  # the ECDFs are compared where x changes
    d_boot = _by_block(lambda w: _ks(w * fs, w * ~fs, step_end), weights[:, order])
    # each relabelling in this parameter's order: the same relabelling of the cases for every
    # parameter, which the family's largest D needs (in the cases' order, the parameters'
    # null distances would be one and the same)
    d_null = _by_block(lambda r: _ks(r[:, order], ~r[:, order], step_end), relabelled)
    edges = np.unique(np.quantile(x, np.linspace(0, 1, BINS + 1)))
    which = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, len(edges) - 2)
    bins = [
        _bin(failed[which == b], low=_num(float(edges[b])), high=_num(float(edges[b + 1])))
        for b in range(len(edges) - 1)
    ]
    return _measure("ks", d, d_boot, d_null, failed, bins)


def _categorical(values, kind, failed, sub, weights, relabelled) -> dict[str, Any]:
    """Categories numbered in the order they first appear."""
    uniq, first, inverse = np.unique(
        values.astype(str) if values.dtype == object else values,
        return_index=True,
        return_inverse=True,
    )
    rank = np.empty(len(uniq), np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(len(uniq))
    codes = rank[inverse.ravel()]
    k = len(uniq)
    counts = np.bincount
    d = _tv(counts(codes[failed], minlength=k)[None], counts(codes[~failed], minlength=k)[None])[0]
    onehot = np.eye(k)[codes[sub]]  # (resampled cases, categories)
    fsub = failed[sub]
    d_boot = _by_block(lambda w: _tv((w * fsub) @ onehot, (w * ~fsub) @ onehot), weights)
    d_null = _by_block(lambda r: _tv(r @ onehot, (~r) @ onehot), relabelled)
    shown = [param_value(values[i], kind) for i in np.sort(first)]
    bins = [_bin(failed[codes == j], value=shown[j]) for j in range(k)]
    return _measure("tv", d, d_boot, d_null, failed, bins)


def _ks_of(x: np.ndarray, failed: np.ndarray) -> float:
    """The KS distance between x's values in the failed cases and in the others."""
    order = np.argsort(x, kind="stable")
    xs, fs = x[order], failed[order]
    del order
    step_end = np.append(xs[1:] != xs[:-1], True)  # the ECDFs are compared where x changes
    del xs
    return float(_ks(fs[None, :], ~fs[None, :], step_end)[0])


def _by_block(f, resamples: np.ndarray) -> np.ndarray:
    """f of each row of resamples, BLOCK rows at a time: f's temporaries are a block's, not
    every resample's (rows are independent, and what they sum are integers: exact)."""
    return np.concatenate([f(resamples[k : k + BLOCK]) for k in range(0, len(resamples), BLOCK)])


def _ks(in_failed: np.ndarray, in_rest: np.ndarray, step_end: np.ndarray) -> np.ndarray:
    """KS distance per row between two weighted samples over the same sorted values."""
    with np.errstate(divide="ignore", invalid="ignore"):  # counts or weights: sums exact
        f = np.cumsum(in_failed, axis=1)[:, step_end] / in_failed.sum(axis=1, keepdims=True)
        s = np.cumsum(in_rest, axis=1)[:, step_end] / in_rest.sum(axis=1, keepdims=True)
    return np.nan_to_num(np.abs(f - s).max(axis=1))


def _tv(counts_failed: np.ndarray, counts_rest: np.ndarray) -> np.ndarray:
    """Total-variation distance per row between two category count vectors."""
    with np.errstate(divide="ignore", invalid="ignore"):
        f = counts_failed / counts_failed.sum(axis=1, keepdims=True)
        s = counts_rest / counts_rest.sum(axis=1, keepdims=True)
    return np.nan_to_num(0.5 * np.abs(f - s).sum(axis=1))


def _measure(measure, d, d_boot, d_null, failed, bins) -> dict[str, Any]:
    lo, hi = np.percentile(d_boot, [2.5, 97.5])
    return {
        "measure": measure,
        "distance": _num(float(d)),
        "ci95": [_num(float(lo)), _num(float(hi))],
        "chance95": None,  # the family's (_family_wise)
        "p_adjusted": None,
        "failed": int(failed.sum()),
        "succeeded": int((~failed).sum()),
        "bins": bins,
        "null": (d, d_null),  # for _family_wise, which takes it out
    }


def _bin(failed: np.ndarray, **where: Any) -> dict[str, Any]:
    n, k = len(failed), int(failed.sum())
    lo, hi = wilson_interval(k, n)
    rate = _num(k / n) if n else None
    return {**where, "cases": n, "failed": k, "failure_rate": rate, "ci95": [_num(lo), _num(hi)]}
