"""The recorded row: each channel of a case's trajectory with its unit, in the order the
loop writes them (core.loop.record_row) and the logs read them."""

from __future__ import annotations

from dockctl.limits import DOCKING_PARAMS, MAX_THRUSTERS, PREDOCK_PARAMS
from dockctl.sim.core.vehicle import ACTUATORS

CHANNELS = (
    ("t", "s"),
    ("phase", "1 pre-docking, 2 docking, 3 done"),
    ("attempt", "descents started"),
    ("abort_reason", "why the last was abandoned: 0 none, 1 target lost, 2 offset, 3 tilt, 4 rule"),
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
