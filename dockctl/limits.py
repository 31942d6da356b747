"""limits: the sizes, constants and codes that the scenario models and the compiled core share.

It imports nothing, so that the compiled core (sim/core) can read it and its cache stamp can
cover it (sim/core/jit.py), and the campaign takes its names from here rather than from the
core. The integers are the loop's; the names are what a summary says."""

from __future__ import annotations

from enum import IntEnum

G = 9.81  # gravity [m/s^2]
MAX_THRUSTERS = 8  # thrusters of a layout at most (model.md sec. 2.2)
# each thruster's name in the summaries (its saturation), in the order of the layout
THRUSTER_NAMES = tuple(f"thruster_{j + 1}" for j in range(MAX_THRUSTERS))
USBL_MAX_DELAY_STEPS = 64  # the navigation filter's history of position estimates
MAX_OUTAGES = 4  # outage windows a sensor may have
PMAX = 40  # pattern points at most: a 6 x 6 grid and the nested square
MAX_MARKERS = PMAX // 4  # markers of a fiducial pattern at most (model.md sec. 6.3)
N_OPTICS = 18  # the rendered camera's optical constants (vision.render.OPTICS)
CAL_SIDES, CAL_CONTRASTS = 8, 7  # a pattern's calibration table: side bins by contrast bins
MAX_WAVES = 256  # components of a sea at most (model.md sec. 2.3)
MAX_PARAMS, MAX_STATE = 128, 128  # a controller's parameters and state, in numbers
# what a controller may keep for the logs (Controller.channels), with each one's length
CHANNELS_KEPT = {"theta_hat": 6, "theta_v_hat": 8, "alpha": 2, "z": 2, "alpha2": 3, "z2": 3}
# the parameter vectors the laws estimate (theta of model.md sec. 4, theta_v of sec. 5), in order
PREDOCK_PARAMS = ("m_u", "m_v", "d_u", "m_r", "m_uv", "d_r")
DOCKING_PARAMS = ("m_u", "d_u", "m_p", "m_vw", "d_p", "m_w", "m_v", "d_w")


class Outcome(IntEnum):
    """How a mission ends (model.md sec. 7); RUNNING is the loop's state before that."""

    RUNNING = 0
    DOCKED = 1
    POSITIONED = 2
    TIMEOUT = 3
    TARGET_LOST = 4
    DIVERGED = 5
    MISSED_PLATFORM = 6
    HARD_LANDING = 7
    TILTED_LANDING = 8
    TUMBLED = 9


OUTCOMES = tuple(o.name.lower() for o in Outcome)  # the names a summary gives, by code


class Abort(IntEnum):
    """Why a descent was abandoned (R11 of docs/robust.md, or a plugin's abort rule)."""

    NONE = 0
    LOST = 1
    OFFSET = 2
    TILT = 3
    PLUGIN = 4


ABORT_REASONS = {
    Abort.LOST: "target lost",
    Abort.OFFSET: "offset past abort_offset_m",
    Abort.TILT: "tilt past abort_tilt_rad",
    Abort.PLUGIN: "the controller's abort rule",
}
