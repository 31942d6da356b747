"""What a simulated case gives back: its outcome, metrics and recorded trajectory.

Plain Python, so that summaries and logs are built without loading the compiled core.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dockctl.limits import OUTCOMES

__all__ = [
    "OUTCOMES",
    "CaseResult",
    "MARGINS",
    "Saturation",
    "margins",
]

SUCCESS_OUTCOMES = frozenset({"docked", "positioned"})
LANDINGS = frozenset({"docked", "missed_platform", "hard_landing", "tilted_landing"})
_LANDING_CODES = [OUTCOMES.index(o) for o in sorted(LANDINGS)]
_ABOVE_CODES = [OUTCOMES.index(o) for o in ("timeout", "target_lost")]  # ended above it
MARGINS = ("offset", "speed", "tilt", "time", "envelope")  # model.md sec. 7.2


@dataclass
class Saturation:
    fraction: float  # of the case's control steps with |commanded| > bound
    duration_s: float
    peak_command: float  # max |commanded| [N or N m]


@dataclass
class CaseResult:
    """Outcome, metrics and (when recorded) the trajectory of one case."""

    outcome: str
    success: bool
    end_time_s: float
    switch_time_s: float | None
    time_to_dock_s: float | None
    landing_offset_m: float | None
    touchdown_speed_mps: float | None
    max_roll_rad: float
    max_pitch_rad: float
    max_lateral_deviation_m: float
    energy_j: float  # propulsive energy of the mission (phases.propulsive_power) [J]
    attempts: int  # descents started (R11: more than one when one was abandoned)
    saturation: dict[str, Saturation]
    diverged_step: int | None
    theta_true: np.ndarray  # (6,) step-1 reduced-model parameters of the truth
    theta_v_true: np.ndarray  # (8,)
    current_n: np.ndarray  # (2,) true current, NED [m/s]
    final_state: np.ndarray  # (12,) the last (finite) state
    trajectory: dict[str, np.ndarray] | None = field(default=None, repr=False)
    margins: dict[str, float | None] = field(default_factory=dict)  # by MARGINS (margins)
    frames: list | None = field(default=None, repr=False)  # a rendered camera's kept frames


def _speed_margin(c: np.ndarray, s: np.ndarray) -> np.ndarray:
    """The touchdown speed's margin: the vertical speed's, or the horizontal's where that
    limit is set and nearer (sec. 7.2)."""
    vertical = _margin(c["max_speed"], s["td_speed"])
    limited = np.isfinite(c["max_hspeed"])
    horizontal = _margin(np.where(limited, c["max_hspeed"], 1.0), s["td_hspeed"])
    return np.where(limited, np.minimum(vertical, horizontal), vertical)


def margins(c: np.ndarray, s: np.ndarray) -> dict[str, np.ndarray]:
    """Each case's margin to each limit (model.md sec. 7.2), from the records of its packed
    constants c (the limits as the core judged them) and its end state s, (N,) each: (limit -
    value) / limit, positive inside the limit and negative past it, NaN where it has none. A
    landing has all four (time: to the time limit); a case the time limit or a lost target
    ended above the platform has, as its time margin, minus the share of the descent still
    to go; the safety envelope's, when there is one, is every case's but a diverged one,
    which has none (a tumble is just past it)."""
    code, x = s["outcome"], s["x"]
    none = np.full(len(s), np.nan)
    landed = np.isin(code, _LANDING_CODES)
    z_plat, z0 = c["platform"][:, 2], c["x0"][:, 2]
    above = np.isin(code, _ABOVE_CODES) & (z_plat > z0)
    with np.errstate(all="ignore"):  # the cases np.where leaves out may divide by zero
        tilt = np.maximum(np.abs(x[:, 3]), np.abs(x[:, 4]))  # as sec. 7 judges
        to_go = -(z_plat - x[:, 2]) / (z_plat - z0)
        out = {
            "offset": np.where(landed, _margin(c["max_offset"], s["td_offset"]), none),
            "speed": np.where(landed, _speed_margin(c, s), none),
            "tilt": np.where(landed, _margin(c["max_tilt"], tilt), none),
            "time": np.where(
                landed,
                _margin(c["n_steps"] * c["dt"], s["end_t"]),
                np.where(above, to_go, none),
            ),
            "envelope": np.where(
                np.isfinite(c["max_attitude"]),
                _margin(c["max_attitude"], np.maximum(s["max_roll"], s["max_pitch"])),
                none,
            ),
        }
    diverged = code == OUTCOMES.index("diverged")
    for v in out.values():
        v[diverged] = np.nan
    return out


def _margin(limit: np.ndarray, value: np.ndarray) -> np.ndarray:
    """(limit - value) / limit: 0 exactly at the limit (the subtraction is zero only for
    equal numbers), so that its sign is the judgement's."""
    return (limit - value) / limit


def least_margin(m: dict[str, float | None]) -> float | None:
    """The normalised minimum of a case's margins: non-negative exactly when it succeeded
    (docked, or positioned); None for a case with no margin (diverged)."""
    known = [v for v in m.values() if v is not None]
    return min(known) if known else None
