"""Per-case summary rows and campaign aggregates: success, time-to-dock, saturation."""

from __future__ import annotations

import math
from collections import Counter
from typing import Any

import numpy as np
from pydantic import ConfigDict
from typing_extensions import TypedDict  # pydantic checks these on Python 3.11 (state.py)

from dockctl.sim.result import OUTCOMES, CaseResult
from dockctl.vehicle import ACTUATORS

FLOAT_DIGITS = 12  # significant digits kept in summaries: far below any physical meaning


def _num(v: float | None) -> float | None:
    """A finite float rounded to FLOAT_DIGITS significant digits, or None."""
    if v is None or not math.isfinite(v):
        return None
    return float(f"{v:.{FLOAT_DIGITS}g}")


class Saturation(TypedDict):
    """One actuator's saturation in one case."""

    __pydantic_config__ = ConfigDict(strict=True, extra="forbid")  # rows read back: exact

    fraction: float | None  # share of the mission's steps at the bound
    duration_s: float | None  # longest stretch at the bound [s]
    peak_command: float | None  # largest |command| before the clip [N or N m]


class CaseRow(TypedDict):
    """One case's summary row, from the simulation's result to summary.json, cases.jsonl, the
    CSV, JUnit and the terminal (the keys and their order are the JSON written)."""

    __pydantic_config__ = ConfigDict(strict=True, extra="forbid")

    id: str
    params: dict[str, Any]  # the swept and drawn values the case used, by dotted path
    seed: int
    success: bool
    outcome: str  # one of sim.result.OUTCOMES, or "error"
    time_to_dock_s: float | None
    switch_time_s: float | None
    end_time_s: float | None
    landing_offset_m: float | None
    touchdown_speed_mps: float | None
    max_roll_rad: float | None
    max_pitch_rad: float | None
    max_lateral_deviation_m: float | None
    diverged_step: int | None
    saturation: dict[str, Saturation]  # by actuator
    log: str | None  # the log's path in the run directory
    error: str | None  # why a case ended in error
    log_error: str | None  # why its log could not be written (the result stands)


def case_row(
    case_id: str, params: dict[str, Any], seed: int, r: CaseResult, log: str | None
) -> CaseRow:
    """The summary row of one case, as written to summary.json and cases.jsonl."""
    return {
        "id": case_id,
        "params": params,
        "seed": seed,
        "success": r.success,
        "outcome": r.outcome,
        "time_to_dock_s": _num(r.time_to_dock_s),
        "switch_time_s": _num(r.switch_time_s),
        "end_time_s": _num(r.end_time_s),
        "landing_offset_m": _num(r.landing_offset_m),
        "touchdown_speed_mps": _num(r.touchdown_speed_mps),
        "max_roll_rad": _num(r.max_roll_rad),
        "max_pitch_rad": _num(r.max_pitch_rad),
        "max_lateral_deviation_m": _num(r.max_lateral_deviation_m),
        "diverged_step": r.diverged_step,
        "saturation": {
            a: {
                "fraction": _num(s.fraction),
                "duration_s": _num(s.duration_s),
                "peak_command": _num(s.peak_command),
            }
            for a, s in r.saturation.items()
        },
        "log": log,
        "error": None,
        "log_error": None,
    }


def failure_reason(row: CaseRow) -> str:
    """Why a case failed, in a sentence (the log's /events, JUnit, the failed-case lists)."""
    o = row["outcome"]
    if o == "timeout":
        return f"time limit reached at {row['end_time_s']:.2f} s"
    if o == "target_lost":
        return "the platform was out of view too long above the blind height"
    if o == "diverged":
        step = row["diverged_step"]
        return f"non-finite or absurd state (or a pitch of 90 degrees) at step {step}"
    if o == "missed_platform":
        return f"landing offset {row['landing_offset_m']:.3f} m above the threshold"
    if o == "hard_landing":
        return f"touchdown speed {row['touchdown_speed_mps']:.3f} m/s above the threshold"
    if o == "tilted_landing":
        return "roll or pitch above the threshold at touchdown"
    if o == "tumbled":
        return f"roll or pitch left the safety envelope at {row['end_time_s']:.2f} s"
    if o == "error":
        return row["error"] or "error"
    return o


def error_row(case_id: str, params: dict[str, Any], seed: int, reason: str) -> CaseRow:
    """The summary row of a case that could not be simulated (outcome `error`)."""
    row = dict.fromkeys(CaseRow.__annotations__)  # every key, in order, None
    empty = Saturation(fraction=None, duration_s=None, peak_command=None)
    row.update(id=case_id, params=params, seed=seed, success=False, outcome="error")
    row.update(saturation={a: dict(empty) for a in ACTUATORS}, error=reason)
    return CaseRow(**row)


ALL_OUTCOMES = (*OUTCOMES, "error")


def wilson_interval(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """95% Wilson score interval of a success rate k / n."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, centre - half), min(1.0, centre + half))


def _stats(
    values: list[float], keys: tuple[str, ...] = ("mean", "p50", "p90", "p99", "max")
) -> dict[str, float | None]:
    """mean, max and percentiles pNN of values (None each when there are none)."""
    if not values:
        return dict.fromkeys(keys)
    a = np.asarray(values)
    out = {}
    for k in keys:
        v = a.mean() if k == "mean" else a.max() if k == "max" else np.percentile(a, int(k[1:]))
        out[k] = _num(float(v))
    return out


def aggregate(rows: list[CaseRow]) -> dict[str, Any]:
    """Campaign-level statistics of case rows."""
    n = len(rows)
    k = sum(r["success"] for r in rows)
    lo, hi = wilson_interval(k, n)
    ttd = [r["time_to_dock_s"] for r in rows if r["time_to_dock_s"] is not None]
    counts = Counter(r["outcome"] for r in rows)
    sat = {}
    for a in ACTUATORS:
        s = [r["saturation"][a] for r in rows if r["saturation"][a]["fraction"] is not None]
        frac = [x["fraction"] for x in s]
        sat[a] = {
            "mean_fraction": _num(float(np.mean(frac))) if s else None,
            "max_fraction": _num(max(frac)) if s else None,
            "cases_saturated": sum(f > 0 for f in frac),
            "max_duration_s": _num(max(x["duration_s"] for x in s)) if s else None,
            "max_peak_command": _num(max(x["peak_command"] for x in s)) if s else None,
        }
    offsets = [r["landing_offset_m"] for r in rows if r["outcome"] == "docked"]
    worst = [
        max(r["saturation"][a]["fraction"] for a in ACTUATORS)
        for r in rows
        if r["saturation"]["tau_u"]["fraction"] is not None
    ]
    return {
        "cases": n,
        "succeeded": k,
        "success_rate": _num(k / n) if n else None,
        "success_rate_ci95": [_num(lo), _num(hi)],
        "time_to_dock_s": _stats(ttd),
        "landing_offset_m": _stats(offsets),
        "outcomes": {o: counts[o] for o in ALL_OUTCOMES if counts[o]},
        "saturation": sat,
        "saturated_fraction_worst": _stats(worst, ("p50", "p95", "max")),
    }


def _label(v: Any) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def by_axis(rows: list[CaseRow], axes: list[str]) -> dict[str, dict[str, Any]]:
    """The aggregate grouped by each swept axis: {path: {value: aggregate}}."""
    out: dict[str, dict[str, Any]] = {}
    for path in axes:
        groups: dict[str, list] = {}
        for r in rows:
            groups.setdefault(_label(r["params"].get(path)), []).append(r)
        out[path] = {value: aggregate(g) for value, g in groups.items()}
    return out
