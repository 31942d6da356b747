"""An unrecorded batch's rows straight from the core's records: the cases table's columns
(report.table.Layout) computed from the batch's constants and end states as arrays, with the
values that sim.row.case_row and Layout.batch make of each case one at a time (the same
bits), but no CaseResult or row dict a case. A case that raised has error_row's row."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pyarrow as pa

from dockctl.campaign import Case
from dockctl.limits import THRUSTER_NAMES
from dockctl.report.table import COUNTS, NUMBERS, SATURATION, Layout, stored
from dockctl.sim.core.vehicle import ACTUATORS
from dockctl.sim.result import MARGINS, OUTCOMES, SUCCESS_OUTCOMES, margins
from dockctl.sim.row import FLOAT_DIGITS

_DOCKED = OUTCOMES.index("docked")
_SUCCESS_CODES = [OUTCOMES.index(o) for o in sorted(SUCCESS_OUTCOMES)]


def batch_rows(
    layout: Layout,
    cases: Sequence[Case],
    params: dict[str, list[Any]],
    consts: np.ndarray,
    states: np.ndarray,
    errors: dict[int, str],
    controllers: Sequence[str],
) -> pa.RecordBatch:
    """The rows of cases (params: the values they used, by path, in their order; consts and
    states: their records, (N,) each; errors: why, by position, of those that raised;
    controllers: what each flew, as rows name it)."""
    ok = np.ones(len(cases), bool)
    ok[list(errors)] = False
    code = states["outcome"]
    cols: list[list[Any]] = [[c.index for c in cases], [c.id for c in cases]]
    cols.append([c.seed for c in cases])
    cols.append((np.isin(code, _SUCCESS_CODES) & ok).tolist())
    named = zip(code.tolist(), ok.tolist(), strict=True)
    cols.append([OUTCOMES[k] if good else "error" for k, good in named])
    m = margins(consts, states)
    numbers = _numbers(states, code, _least(m))
    cols += [_rounded(numbers[n], ok) for n in NUMBERS]
    cols.append(_where(ok, states["attempts"].tolist()))
    diverged = ok & (states["diverged_step"] >= 0)
    cols.append(_where(diverged, states["diverged_step"].tolist()))
    cols += [_rounded(m[k], ok) for k in MARGINS]
    for p, kind in layout.params:
        values = params.get(p, [None] * len(cases))
        cols.append([stored(v) for v in values] if kind == "json" else values)
    for a in layout.saturation:
        cols += _saturation(a, consts, states, ok)
    cols.append(_where(ok, controllers))
    cols += [[None] * len(cases), [errors.get(k) for k in range(len(cases))], [None] * len(cases)]
    return layout.assembled(cols)


def _numbers(s: np.ndarray, code: np.ndarray, least: np.ndarray) -> dict[str, np.ndarray]:
    """The row's numbers (NaN where it has none) as sim.mission._result and case_row take
    them from the end state."""
    return {
        "time_to_dock_s": np.where(code == _DOCKED, s["td_t"], np.nan),
        "switch_time_s": s["switch_t"],
        "end_time_s": s["end_t"],
        "landing_offset_m": s["td_offset"],
        "touchdown_speed_mps": s["td_speed"],
        "max_roll_rad": s["max_roll"],
        "max_pitch_rad": s["max_pitch"],
        "max_lateral_deviation_m": s["max_lat"],
        "energy_j": s["energy"],
        "margin": least,
    }


def _least(m: dict[str, np.ndarray]) -> np.ndarray:
    """sim.result.least_margin of each case: the first least of its margins in MARGINS' order
    (as Python's min picks between 0.0 and -0.0), NaN where it has none."""
    out = np.full(len(m[MARGINS[0]]), np.nan)
    for k in MARGINS:
        v = m[k]
        take = ~np.isnan(v) & (np.isnan(out) | (v < out))
        out[take] = v[take]
    return out


def _saturation(a: str, c: np.ndarray, s: np.ndarray, ok: np.ndarray) -> list[list[float | None]]:
    """An actuator's (or a thruster's) fraction, duration and peak command columns, as
    sim.mission._saturation gives them: a thruster only in the cases that have it."""
    n_ctl = np.maximum(s["ctl_steps"], 1.0)
    if a in ACTUATORS:
        j = ACTUATORS.index(a)
        k, peak, has = s["sat_steps"][:, j], s["peak"][:, j], ok
    else:
        j = THRUSTER_NAMES.index(a)
        k, peak = s["thr_sat_steps"][:, j], s["thr_peak"][:, j]
        has = ok & c["thr_on"].astype(bool) & (j < c["n_thr"])
    return [_rounded(k / n_ctl, has), _rounded(k * c["dt"], has), _rounded(peak, has)]


_ROUND = f"{{:.{FLOAT_DIGITS}g}}".format  # sim.row.rounded's format, made once


def _rounded(v: np.ndarray, keep: np.ndarray) -> list[float | None]:
    """sim.row.rounded of each value kept (None for the others)."""
    kept = keep & np.isfinite(v)
    if kept.all():
        return list(map(float, map(_ROUND, v.tolist())))
    out: list[float | None] = [None] * len(v)
    for i, x in zip(np.flatnonzero(kept).tolist(), v[kept].tolist(), strict=True):
        out[i] = float(_ROUND(x))
    return out


def _where(keep: np.ndarray, values: list[Any]) -> list[Any]:
    return [v if k else None for v, k in zip(values, keep.tolist(), strict=True)]


if SATURATION != ("fraction", "duration_s", "peak_command") or COUNTS != (
    "attempts",
    "diverged_step",
):
    raise ImportError("runner.rows builds report.table's columns in their order")
