"""Campaign aggregates of the case rows: success with its interval, time to dock, saturation,
and the same grouped by each swept axis."""

from __future__ import annotations

import json
import math
from collections import Counter
from typing import Any

import numpy as np

from dockctl.sim.core.vehicle import ACTUATORS
from dockctl.sim.row import ALL_OUTCOMES, FLOAT_DIGITS
from dockctl.sim.row import rounded as _num


def wilson_interval(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """95% Wilson score interval of a success rate k / n."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, centre - half), min(1.0, centre + half))


CACHED_ROWS = 100_000  # a larger table's columns are read again where used, not kept


class Columns:
    """The columns of a cases table (report.table.Table) for the cases at positions (all when
    None): each column of a table of up to CACHED_ROWS is read once for all the groups that
    slice it."""

    def __init__(self, table: Any, at: np.ndarray | None = None, cache: dict | None = None):
        self.table, self.at = table, at
        self.cache = {} if cache is None else cache

    def __len__(self) -> int:
        return len(self.table) if self.at is None else len(self.at)

    def __getitem__(self, name: str) -> np.ndarray:
        full = self.cache.get(name)
        if full is None:
            full = self.table.column(name)
            if len(self.table) <= CACHED_ROWS:
                self.cache[name] = full
        return full if self.at is None else full[self.at]

    def where(self, mask: np.ndarray) -> Columns:
        """The cases of these columns where mask holds."""
        at = np.flatnonzero(mask)
        return Columns(self.table, at if self.at is None else self.at[at], self.cache)

    @property
    def saturation(self) -> tuple[str, ...]:
        return self.table.layout.saturation

    @property
    def params(self) -> dict[str, str]:
        return dict(self.table.layout.params)


def _stats(
    values: np.ndarray, keys: tuple[str, ...] = ("mean", "p50", "p90", "p99", "max")
) -> dict[str, float | None]:
    """mean, min, max and percentiles pNN of values (None each when there are none)."""
    if not len(values):
        return dict.fromkeys(keys)
    a = np.asarray(values)
    whole = {"mean": np.mean, "min": np.min, "max": np.max}
    out = {}
    for k in keys:
        v = whole[k](a) if k in whole else np.percentile(a, int(k[1:]))
        out[k] = _num(float(v))
    return out


MARGIN_STATS = ("min", "p1", "p5", "p50")  # the low end is what a margin is read for


def _present(a: np.ndarray) -> np.ndarray:
    """The numbers of a column that are not null (NaN)."""
    return a[~np.isnan(a)]


def docked_by_attempt(c: Columns) -> dict[str, int]:
    """How many cases docked on their first descent, their second, ... (R11), by attempt."""
    counts = Counter(int(a) for a in c["attempts"][c["outcome"] == "docked"])
    return {str(k): counts[k] for k in sorted(counts)}


def time_to_dock_by_attempt(c: Columns) -> dict[str, float]:
    """The median time to dock of the cases that docked on their first descent, their
    second, ... (R11): what each retry costs."""
    ttd = c["time_to_dock_s"]
    docked = (c["outcome"] == "docked") & ~np.isnan(ttd)
    attempts = c["attempts"][docked]
    return {
        str(int(k)): _num(float(np.median(ttd[docked][attempts == k]))) for k in np.unique(attempts)
    }


def within_attempts(by_attempt: dict[str, int], cases: int) -> str:
    """The share of the cases docked within 1, 2, ... descents, in words."""
    total, parts = 0, []
    for k, n in by_attempt.items():
        total += n
        parts.append(f"within {k} descent{'s' if k != '1' else ''} {100 * total / cases:.1f}%")
    return ", ".join(parts)


def spread_lines(agg: dict[str, Any]) -> list[str]:
    """Time to dock, energy and the least margin over the cases that have them."""
    ttd, energy, margin = agg["time_to_dock_s"], agg["energy_j"], agg["margin"]
    lines = []
    if ttd["p50"] is not None:
        lines.append(
            f"time to dock: p50 {ttd['p50']:.2f} s, p90 {ttd['p90']:.2f} s, max {ttd['max']:.2f} s"
        )
    if energy["p50"] is not None:
        kj = {k: energy[k] / 1000 for k in ("p50", "p90", "max")}
        lines.append(
            f"energy: p50 {kj['p50']:.2f} kJ, p90 {kj['p90']:.2f} kJ, max {kj['max']:.2f} kJ"
        )
    if margin["min"] is not None:
        lines.append(
            f"least margin: min {margin['min']:.3f}, p5 {margin['p5']:.3f}, "
            f"p50 {margin['p50']:.3f} (below 0: failed)"
        )
    return lines


def attempt_lines(agg: dict[str, Any]) -> list[str]:
    """The share docked within each number of descents and their median times to dock, in
    words, when a case needed more than one (docs/robust.md R11); else nothing."""
    if len(by_attempt := agg["docked_by_attempt"]) < 2:
        return []
    times = agg["time_to_dock_by_attempt"].items()
    return [
        "docked " + within_attempts(by_attempt, agg["cases"]),
        "median time to dock: " + ", ".join(f"{t:.1f} s on descent {k}" for k, t in times),
    ]


def logs_lines(meta: dict[str, Any]) -> list[str]:
    """Which failed cases have a log when --max-logs left some out, in words; else nothing."""
    if not (left_out := meta.get("logs_left_out")):
        return []
    n = meta["max_logs"]
    return [f"logs: of the first {n} failed cases; {left_out} left out (--max-logs {n})"]


def _saturation(c: Columns) -> dict[str, dict[str, Any]]:
    """Each axis's saturation over the cases, then each thruster's that a case reports."""
    out = {}
    for a in c.saturation:
        frac = c[f"{a}.fraction"]
        has = ~np.isnan(frac)
        if a not in ACTUATORS and not has.any():
            continue
        f = frac[has]
        out[a] = {
            "mean_fraction": _num(float(np.mean(f))) if len(f) else None,
            "max_fraction": _num(float(f.max())) if len(f) else None,
            "cases_saturated": int((f > 0).sum()),
            "max_duration_s": _num(float(c[f"{a}.duration_s"][has].max())) if len(f) else None,
            "max_peak_command": _largest(_present(c[f"{a}.peak_command"][has])),
        }
    return out


def _largest(values: np.ndarray) -> float | None:
    """The largest of the values (a diverged case's peak is null), or None."""
    return _num(float(values.max())) if len(values) else None


def aggregate(c: Columns) -> dict[str, Any]:
    """Campaign-level statistics of the cases of c."""
    n = len(c)
    k = int(c["success"].sum())
    lo, hi = wilson_interval(k, n)
    outcome = c["outcome"]
    counts = Counter(outcome)  # one distinct text an outcome: no list of a million
    has = ~np.isnan(c["tau_u.fraction"])
    worst = c[f"{ACTUATORS[0]}.fraction"][has]
    for a in ACTUATORS[1:]:
        worst = np.maximum(worst, c[f"{a}.fraction"][has])
    return {
        "cases": n,
        "succeeded": k,
        "success_rate": _num(k / n) if n else None,
        "success_rate_ci95": [_num(lo), _num(hi)],
        "time_to_dock_s": _stats(_present(c["time_to_dock_s"])),
        "landing_offset_m": _stats(c["landing_offset_m"][outcome == "docked"]),
        "energy_j": _stats(_present(c["energy_j"])),
        "margin": _stats(_present(c["margin"]), MARGIN_STATS),
        "docked_by_attempt": docked_by_attempt(c),
        "time_to_dock_by_attempt": time_to_dock_by_attempt(c),
        "outcomes": {o: counts[o] for o in ALL_OUTCOMES if counts[o]},
        "log_errors": int(np.count_nonzero(c["log_error"] != None)),  # noqa: E711
        "saturation": _saturation(c),
        "saturated_fraction_worst": _stats(worst, ("p50", "p95", "max")),
    }


def axis_label(v: Any) -> str:
    """A swept value as its group's key: a float to the digits summaries keep (%g's six
    would merge 0.1000001 with 0.1000002)."""
    return f"{v:.{FLOAT_DIGITS}g}" if isinstance(v, float) else str(v)


def axis_groups(c: Columns, path: str) -> dict[str, np.ndarray]:
    """Which of c's cases have each label of a parameter's value, in the order each
    label first appears."""
    values = c[f"param.{path}"]
    kind = c.params[path]
    uniq, first, inverse = np.unique(
        values.astype(str) if values.dtype == object else values,
        return_index=True,
        return_inverse=True,
    )
    groups: dict[str, list[int]] = {}
    for u in np.argsort(first, kind="stable"):
        groups.setdefault(axis_label(param_value(values[first[u]], kind)), []).append(u)
    return {label: np.isin(inverse, us) for label, us in groups.items()}


def param_value(v: Any, kind: str) -> Any:
    """A parameter's stored value as the case used it (a null number is None)."""
    if kind == "json":
        return None if v is None else json.loads(v)
    if kind in ("float", "int") and isinstance(v, float) and math.isnan(v):
        return None
    if kind == "int":
        return int(v)
    return v.item() if isinstance(v, np.generic) else v


def by_axis(c: Columns, axes: list[str]) -> dict[str, dict[str, Any]]:
    """The aggregate grouped by each swept axis: {path: {value: aggregate}}."""
    out: dict[str, dict[str, Any]] = {}
    for path in axes:
        groups = axis_groups(c, path)
        out[path] = {v: aggregate(c.where(mask)) for v, mask in groups.items()}
    return out
