"""What a simulated case gives back: its outcome, metrics and recorded trajectory.

Plain Python, so that summaries and logs are built without loading the compiled core.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dockctl.campaign.propulsion import MAX_THRUSTERS
from dockctl.campaign.scenario import DOCKING_PARAMS, OUTCOMES, PREDOCK_PARAMS
from dockctl.sim.vehicle import ACTUATORS

__all__ = [
    "CHANNELS",
    "CHANNEL_NAMES",
    "NAVIGATION_CHANNELS",
    "SAMPLE_CHANNELS",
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
# why a descent was abandoned (sim.layout.ABORT_LOST, ABORT_OFFSET, ABORT_TILT; R11)
ABORT_REASONS = {1: "target lost", 2: "offset past abort_offset_m", 3: "tilt past abort_tilt_rad"}

CHANNELS = (
    ("t", "s"),
    ("phase", "1 pre-docking, 2 docking, 3 done"),
    ("attempt", "descents started"),
    ("abort_reason", "why the last was abandoned: 0 none, 1 target lost, 2 offset, 3 tilt"),
    *((n, "m") for n in ("x", "y", "z")),
    *((n, "rad") for n in ("phi", "theta", "psi")),
    *((n, "m/s") for n in ("u_r", "v_r", "w")),
    *((n, "rad/s") for n in ("p", "q", "r")),
    *((n, "m/s") for n in ("u_g", "v_g", "w_g")),
    ("v_cx", "m/s"),  # the true current at the vehicle, north
    ("v_cy", "m/s"),  # and east
    *((f"{a}_cmd", "N or N m") for a in ACTUATORS),
    *((a, "N or N m") for a in ACTUATORS),
    *((f"{a}_saturated", "0/1") for a in ACTUATORS),
    # each thruster's thrust (sec. 2.2; 0 under propulsion.model ideal)
    *((f"thrust_{j + 1}", "N") for j in range(MAX_THRUSTERS)),
    ("eps", "m"),
    ("gamma", "rad"),
    ("alpha_u", "m/s"),
    ("alpha_r", "rad/s"),
    ("z_u", "m/s"),
    ("z_r", "rad/s"),
    ("x_hat", "m"),
    ("y_hat", "m"),
    ("v_wx_hat", "m/s"),
    ("v_wy_hat", "m/s"),
    ("V_w_hat", "m/s"),
    ("psi_w_hat", "rad"),
    *((f"theta_hat_{p}", "SI") for p in PREDOCK_PARAMS),
    *((f"theta_v_hat_{p}", "SI") for p in DOCKING_PARAMS),
    ("e_u", "m"),
    ("e_v", "m"),
    ("e_w", "m"),
    ("alpha_u2", "m/s"),
    ("alpha_p", "rad/s"),
    ("alpha_w", "m/s"),
    ("z_u2", "m/s"),
    ("z_p", "rad/s"),
    ("z_w", "m/s"),
    ("target_seen", "0/1"),
    ("visible_points", "count"),
    ("residual_px", "px"),
    # what the laws are given (the navigation filter's estimate in the filtered mode), its
    # standard deviations (0 outside the filtered mode) and the AHRS heading bias
    *((f"nav_{n}", "m") for n in ("x", "y", "z")),
    *((f"nav_{n}", "rad") for n in ("phi", "theta", "psi")),
    *((f"nav_{n}", "m/s") for n in ("u_r", "v_r", "w")),
    *((f"nav_{n}", "m/s") for n in ("v_cx", "v_cy")),
    *((f"nav_sd_{n}", "m") for n in ("x", "y", "z")),
    *((f"nav_sd_{n}", "m/s") for n in ("u_r", "v_r", "w", "v_cx", "v_cy")),
    ("nav_sd_heading_bias", "rad"),
    ("nav_heading_bias", "rad"),
    ("heading_bias", "rad"),
    # each sensor's last sample as it arrived, after the time it arrived (-1 before the first):
    # USBL fixes with their age, DVL ground velocity (body), depth, each accepted or rejected
    # by the filter's gate, AHRS attitude (its heading biased), camera frames (the visual error
    # the frame measured)
    *((f"usbl_{n}", u) for n, u in (("t", "s"), ("x", "m"), ("y", "m"), ("age", "s"))),
    ("usbl_accepted", "0/1 (the filter's gate)"),
    *((f"dvl_{n}", u) for n, u in (("t", "s"), ("u", "m/s"), ("v", "m/s"), ("w", "m/s"))),
    ("dvl_accepted", "0/1 (the filter's gate)"),
    ("depth_t", "s"),
    ("depth_z", "m"),
    ("depth_accepted", "0/1 (the filter's gate)"),
    *((f"ahrs_{n}", u) for n, u in (("t", "s"), ("phi", "rad"), ("theta", "rad"), ("psi", "rad"))),
    ("frame_t", "s"),
    *((f"frame_{n}", "m") for n in ("e_u", "e_v", "e_w")),
    ("frame_points", "count (detected and used)"),
    ("frame_seen", "0/1"),
    ("frame_rejected", "count (outliers the robust fit rejected)"),
)
CHANNEL_NAMES = tuple(name for name, _ in CHANNELS)
# the navigation block (the /navigation channel of a log) and the sensors' samples after it
NAVIGATION_CHANNELS = CHANNEL_NAMES[CHANNEL_NAMES.index("nav_x") : CHANNEL_NAMES.index("usbl_t")]
SAMPLE_CHANNELS = CHANNEL_NAMES[CHANNEL_NAMES.index("usbl_t") :]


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
