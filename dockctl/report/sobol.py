"""Sobol indices of a campaign drawn on Saltelli's design (`monte_carlo: {sampler: saltelli}`,
`analysis: {sobol: [metrics]}`), with SALib: for each metric and drawn parameter, the
first-order index S1 (the share of the metric's variance that the parameter explains alone)
and the total-order index ST (alone and in every interaction), each with its 95% bootstrap
interval. ST well above S1 is an interaction that a ranking of the parameters one at a time
(the failure drivers) cannot show.
"""

from __future__ import annotations

import math
from statistics import NormalDist
from typing import Any

import numpy as np

from dockctl.campaign import MonteCarlo
from dockctl.report.metrics import Columns

RESAMPLES = 1000  # bootstrap resamples of each index's interval
SEED = 27  # their seed: a summary gives the same intervals every time
INTERACTION = 0.05  # ST - S1 above this (and above its uncertainty) is pointed out


def sobol_indices(c: Columns, mc: MonteCarlo, metrics: list[str]) -> dict[str, Any]:
    """The indices of each metric over the drawn parameters, from the cases of the whole
    design in index order (an incomplete run has none: Saltelli's estimators need every
    case of the design)."""
    n = mc.draws
    out: dict[str, Any] = {"base_samples": mc.cases, "cases": n, "metrics": {}}
    if len(c) != n or not np.array_equal(c["index"], np.arange(n)):
        out["missing"] = n - len(c)
        return out
    for metric in metrics:
        out["metrics"][metric] = _indices(_values(c, metric), mc)
    return out


def independent(c: Columns, mc: MonteCarlo) -> np.ndarray:
    """Which cases of Saltelli's design are independent draws: its A and B rows (the first
    and the last of each base sample's block: the rows between share all but one value with
    them, so that counting them as draws of their own would overstate what the cases show)."""
    step = mc.draws // mc.cases
    j = (c["index"] % mc.draws) % step
    return (j == 0) | (j == step - 1)


def _values(c: Columns, metric: str) -> np.ndarray:
    """The metric of every case as float (success as 0 or 1; a missing value NaN)."""
    return c["success"].astype(float) if metric == "success" else c[metric].astype(float)


def _indices(y: np.ndarray, mc: MonteCarlo) -> dict[str, Any]:
    missing = int(np.count_nonzero(~np.isfinite(y)))
    if missing:
        return {"why_none": f"{missing} cases have no value (Saltelli's estimators need all)"}
    if np.var(y) == 0.0:
        return {"why_none": f"the same value in every case ({y[0]:.6g}): no variance to share"}
    from SALib.analyze import sobol  # imported here: a second (it loads pandas)

    cube = {"num_vars": len(mc.params), "names": list(mc.params)}
    s = sobol.analyze(
        cube, y, calc_second_order=mc.second_order, num_resamples=RESAMPLES, seed=SEED
    )
    rows = []
    for j, path in enumerate(mc.params):
        s1, st = _num(s["S1"][j]), _num(s["ST"][j])
        rows.append(
            {
                "param": path,
                "S1": s1,
                "S1_ci95": _interval(s["S1"][j], s["S1_conf"][j]),
                "ST": st,
                "ST_ci95": _interval(s["ST"][j], s["ST_conf"][j]),
                "interaction": None if s1 is None or st is None else st - s1,
            }
        )
    out: dict[str, Any] = {"params": rows}
    if mc.second_order:
        names = list(mc.params)
        out["S2"] = [
            {"params": [names[i], names[k]], "S2": _num(s["S2"][i, k]),
             "S2_ci95": _interval(s["S2"][i, k], s["S2_conf"][i, k])}
            for i in range(len(names)) for k in range(i + 1, len(names))
        ]  # fmt: skip
    return out


def interactions(entry: dict[str, Any]) -> list[dict[str, Any]]:
    """The parameters whose total-order index exceeds their first-order one by more than
    INTERACTION and more than the two 95% intervals' half-widths together, widened for the
    family of parameters pointed out from (Bonferroni: the half-widths of 95% intervals
    scaled to 1 - 5%/D ones, D the drawn parameters), so that of many parameters without an
    interaction none is pointed out by chance alone."""
    rows = entry.get("params", [])
    wider = NormalDist().inv_cdf(1 - 0.025 / max(len(rows), 1)) / NormalDist().inv_cdf(0.975)
    out = []
    for r in rows:
        if r["interaction"] is None or r["S1_ci95"] is None or r["ST_ci95"] is None:
            continue
        spread = math.hypot(*(0.5 * (r[k][1] - r[k][0]) for k in ("S1_ci95", "ST_ci95")))
        if r["interaction"] > max(INTERACTION, wider * spread):
            out.append(r)
    return out


def leading(entry: dict[str, Any], k: int = 3) -> list[dict[str, Any]]:
    """The k parameters of the largest total-order index."""
    rows = [r for r in entry.get("params", []) if r["ST"] is not None]
    return sorted(rows, key=lambda r: -r["ST"])[:k]


def _num(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


def _interval(v: float, half: float) -> list[float] | None:
    if not (math.isfinite(v) and math.isfinite(half)):
        return None
    return [float(v - half), float(v + half)]


SOBOL_NOTE = (
    "S1, a parameter's first-order Sobol index, is the share of the metric's variance it "
    "explains alone; ST, its total-order index, the share it takes part in, alone or in "
    "interactions with the others. Their 95% intervals are bootstrap intervals over the "
    "design (SALib). ST well above S1 is an interaction: the parameter matters through the "
    "others, which ranking the parameters one at a time (the failure drivers) cannot show."
)


def sobol_note(sobol: dict[str, Any]) -> str:
    """What the indices are, of which design, and whether it finished."""
    design = f"Saltelli's design of {sobol['base_samples']} base samples, {sobol['cases']} cases"
    if "missing" in sobol:
        return f"None: {sobol['missing']} cases of {design} did not finish."
    return f"{SOBOL_NOTE} From {design}."


def table(entry: dict[str, Any]) -> tuple[list[str], list[list[str]]]:
    """A metric's indices, by total order (the largest first)."""
    head = ["parameter", "S1", "S1 95% CI", "ST", "ST 95% CI", "ST - S1"]
    return head, [
        [r["param"], _f(r["S1"]), _ci(r["S1_ci95"]), _f(r["ST"]), _ci(r["ST_ci95"]),
         _f(r["interaction"])]
        for r in sorted(entry.get("params", []), key=lambda r: -(r["ST"] or 0.0))
    ]  # fmt: skip


def interaction_lines(metric: str, entry: dict[str, Any]) -> list[str]:
    """Where a metric's total-order index is well above the first-order one."""
    return [
        f"{r['param']}: ST {r['ST']:.2f} against S1 {r['S1']:.2f}: {r['interaction']:.2f} of "
        f"the variance of {metric} comes through its interactions with the other parameters"
        for r in interactions(entry)
    ]


def terminal_lines(sobol: dict[str, Any]) -> list[str]:
    """One line a metric: its leading parameters by total order, or why it has none."""
    if "missing" in sobol:
        return [f"sobol: none ({sobol['missing']} cases of Saltelli's design did not finish)"]
    out = []
    for metric, entry in sobol["metrics"].items():
        if "why_none" in entry:
            out.append(f"sobol {metric}: none ({entry['why_none']})")
            continue
        lead = ", ".join(f"{r['param']} {r['ST']:.2f} ({r['S1']:.2f})" for r in leading(entry))
        more = [r["param"] for r in interactions(entry)]
        tail = f"; interactions: {', '.join(more)}" if more else ""
        out.append(f"sobol {metric}: ST (S1) {lead}{tail}")
    return out


def _f(v: float | None) -> str:
    return "-" if v is None else f"{v:.3f}"


def _ci(v: list[float] | None) -> str:
    return "-" if v is None else f"{v[0]:.3f} - {v[1]:.3f}"
