"""A case's result as its summary row (CaseRow): what the cases table (a row each),
summary.json (its failed cases), JUnit, the logs and the terminal show of it. Plain Python,
so that summaries and logs are built without loading the compiled core."""

from __future__ import annotations

import math
import re
from typing import Any, NotRequired

from pydantic import ConfigDict, TypeAdapter, ValidationError
from typing_extensions import TypedDict  # pydantic checks these on Python 3.11 (runner.state)

from dockctl.limits import THRUSTER_NAMES
from dockctl.sim.core.vehicle import ACTUATORS
from dockctl.sim.result import MARGINS, OUTCOMES, SUCCESS_OUTCOMES, CaseResult, least_margin

_EXACT = ConfigDict(strict=True, extra="forbid", allow_inf_nan=False)  # rows read back
FLOAT_DIGITS = 12  # significant digits kept in summaries: far below any physical meaning


def rounded(v: float | None) -> float | None:
    """A finite float rounded to FLOAT_DIGITS significant digits, or None."""
    if v is None or not math.isfinite(v):
        return None
    return float(f"{v:.{FLOAT_DIGITS}g}")


class Saturation(TypedDict):
    """One actuator's saturation in one case."""

    __pydantic_config__ = _EXACT

    fraction: float | None  # share of the mission's steps at the bound
    duration_s: float | None  # longest stretch at the bound [s]
    peak_command: float | None  # largest |command| before the clip [N or N m]


class Margins(TypedDict):
    """A case's margin to each limit (model.md sec. 7.2; sim.result.MARGINS), None where it
    has none."""

    __pydantic_config__ = _EXACT

    offset: float | None
    speed: float | None
    tilt: float | None
    time: float | None
    envelope: float | None


class CaseRow(TypedDict):
    """One case's summary row, from the simulation's result to the cases table, summary.json,
    JUnit and the terminal (the keys and their order are the JSON written)."""

    __pydantic_config__ = _EXACT

    id: str
    params: dict[str, Any]  # the swept and drawn values the case used, by dotted path
    seed: int
    success: bool
    outcome: str  # one of sim.result.OUTCOMES, or "error"
    # the controller flown, with its package and version: "los_pid (dockctl-los-pid 0.1.0)"
    controller: NotRequired[str | None]
    time_to_dock_s: float | None
    switch_time_s: float | None
    end_time_s: float | None
    landing_offset_m: float | None
    touchdown_speed_mps: float | None
    max_roll_rad: float | None
    max_pitch_rad: float | None
    max_lateral_deviation_m: float | None
    energy_j: float | None  # the mission's propulsive energy [J]
    margin: float | None  # the least of margins: >= 0 exactly when the case succeeded
    attempts: int | None  # descents started (control.max_attempts)
    diverged_step: int | None
    saturation: dict[str, Saturation]  # by actuator
    margins: Margins
    log: str | None  # the log's path in the run directory
    error: str | None  # why a case ended in error
    log_error: str | None  # why its log could not be written (the result stands)


# What a row's numbers can be (the cases table read back is checked against them): a mission
# ends within the largest time limit, 10 km off (sim.core.phases' ABSURD_DISTANCE), at 50 m/s.
_T = 36000.0
_RANGES = {
    **dict.fromkeys(("time_to_dock_s", "switch_time_s", "end_time_s", "duration_s"), (0.0, _T)),
    **dict.fromkeys(("landing_offset_m", "max_lateral_deviation_m"), (0.0, 1e5)),
    **dict.fromkeys(("touchdown_speed_mps", "max_roll_rad", "max_pitch_rad"), (0.0, 1e3)),
    **dict.fromkeys(("energy_j", "peak_command"), (0.0, 1e12)),
    "attempts": (0, 10),  # control.max_attempts' bound
    "diverged_step": (-1, 2**53),
    "fraction": (0.0, 1.0),
}


def value_range(column: str) -> tuple[float, float] | None:
    """(low, high) of what dockctl writes in a cases table's column (None: the campaign's
    own values, or text); margins are (limit - value) / limit, at most 1."""
    if column == "margin" or column.startswith("margin."):
        return (-math.inf, 1.0)
    if column.startswith("param."):
        return None
    return _RANGES.get(column, _RANGES.get(column.rsplit(".", 1)[-1]))


def case_row(
    case_id: str,
    params: dict[str, Any],
    seed: int,
    r: CaseResult,
    log: str | None,
    controller: str | None = None,
) -> CaseRow:
    """The summary row of one case, as the cases table and summary.json hold it."""
    return {
        "id": case_id,
        "params": params,
        "seed": seed,
        "success": r.success,
        "outcome": r.outcome,
        "controller": controller,
        "time_to_dock_s": rounded(r.time_to_dock_s),
        "switch_time_s": rounded(r.switch_time_s),
        "end_time_s": rounded(r.end_time_s),
        "landing_offset_m": rounded(r.landing_offset_m),
        "touchdown_speed_mps": rounded(r.touchdown_speed_mps),
        "max_roll_rad": rounded(r.max_roll_rad),
        "max_pitch_rad": rounded(r.max_pitch_rad),
        "max_lateral_deviation_m": rounded(r.max_lateral_deviation_m),
        "energy_j": rounded(r.energy_j),
        "margin": rounded(least_margin(r.margins)),
        "attempts": r.attempts,
        "diverged_step": r.diverged_step,
        "saturation": {
            a: {
                "fraction": rounded(s.fraction),
                "duration_s": rounded(s.duration_s),
                "peak_command": rounded(s.peak_command),
            }
            for a, s in r.saturation.items()
        },
        "margins": Margins(**{m: rounded(r.margins[m]) for m in MARGINS}),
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
        v = row["touchdown_speed_mps"]
        return f"touchdown too fast: vertical {v:.3f} m/s, or sliding above the horizontal limit"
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
    row.update(margins=Margins(**dict.fromkeys(MARGINS)))
    return CaseRow(**row)


ALL_OUTCOMES = (*OUTCOMES, "error")


_ROW = TypeAdapter(CaseRow)
_CASE_ID = re.compile(r"c\d{1,18}(_[A-Za-z0-9._+-]*)*")  # what campaign.Cases names


def _shown(text: str, at_most: int = 40) -> str:
    return repr(text if len(text) <= at_most else f"{text[:at_most]}...")


def row_problem(row: Any) -> str | None:
    """Why row read back is not a summary row as dockctl writes them, or None: its shape (every
    key, typed, numbers finite), its id, its outcome, success that is docking (or positioning),
    a saturation entry per actuator (then per thruster), and a log, if any, at the case's own
    path in logs/."""
    try:
        _ROW.validate_python(row)
    except ValidationError as exc:
        return validation_problem(exc)
    if not _CASE_ID.fullmatch(row["id"]):
        return f"id {_shown(row['id'])} is not a case id (cNNNN and its swept values)"
    if row["outcome"] not in ALL_OUTCOMES:
        return f"outcome {row['outcome']!r} is not one of {', '.join(ALL_OUTCOMES)}"
    if row["success"] != (row["outcome"] in SUCCESS_OUTCOMES):
        return f"success {str(row['success']).lower()} with outcome {row['outcome']}"
    if problem := saturation_problem(row["saturation"]):
        return problem
    if row["log"] not in (None, f"logs/{row['id']}.mcap"):
        return f"log {row['log']!r} is not the case's log (logs/{row['id']}.mcap)"
    return None


def saturation_problem(saturation: dict[str, Any]) -> str | None:
    """Why saturation entries are not by axis (then by thruster, model.md sec. 2.2), or None."""
    names = list(saturation)
    if names[: len(ACTUATORS)] != list(ACTUATORS) or any(
        n not in THRUSTER_NAMES for n in names[len(ACTUATORS) :]
    ):
        return f"saturation is not by actuator ({', '.join(ACTUATORS)}, then thruster_N)"
    return None


def validation_problem(exc: ValidationError) -> str:
    """The first problem of a ValidationError, as `where: what`."""
    e = exc.errors(include_url=False)[0]
    return f"{'.'.join(map(str, e['loc'])) or 'the document'}: {e['msg']}"
