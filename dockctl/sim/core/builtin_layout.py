"""The built-in controllers' records over a plugin's arrays (core.builtin), apart from the
loop's records (core.layout) that they are made of.

Their parameters are the constants of the case that their laws read, under the record's own
names (packed from it by sim.pack), and their state holds the laws' own states and the
signals they read and write, under the names core.builtin's and core.robust's laws give
them, so that the same functions give the same bits as in the loop."""

from __future__ import annotations

import numpy as np

from dockctl.limits import MAX_PARAMS, MAX_STATE
from dockctl.sim.core.layout import CONSTANTS

BUILTIN_PARAMS = np.dtype(
    [
        (name, "f8", CONSTANTS.fields[name][0].shape)
        for name in (
            *("dt", "z_dp", "platform", "tau_max", "m_zg", "Z_r", "w_0", "theta0", "theta_v0"),
            *("k_u", "k_r", "k_tu", "k_tr", "Gamma", "k_z", "k_w", "k_phi", "k_p"),
            *("k_eu", "k_ev", "k_ew", "k_tu2", "k_tw", "k_tp", "k_psi", "k_rr", "Gamma_v"),
            *("u_max", "u_quiet", "omega_f", "eps_floor", "alpha_r_max", "eps_near", "k_x"),
            *("k_i", "k_lat", "k_hold", "hold_time", "track_current", "min_current"),
            *("lost_timeout", "blind_height", "abort_height", "abort_offset", "abort_tilt"),
            *("theta_lo", "theta_hi", "theta_v_lo", "theta_v_hi", "h_floor", "level_height"),
            *("phi_max", "k_roll", "switch_r_max", "switch_v_max", "switch_eps_max"),
            *("switch_wait", "k_crab", "k_roll_lat", "munk_uw", "td_gate", "zgW_nom", "Dq_nom"),
        )
    ]
)
BUILTIN_STATE = np.dtype(
    [
        ("started", "f8"),  # 1 once its estimates have their initial values
        ("fresh1", "f8"),  # first step of this step 1
        ("fresh2", "f8"),
        ("theta", "f8", (6,)),  # theta^
        ("theta_v", "f8", (8,)),  # theta^_v
        ("alpha1_prev", "f8", (2,)),  # (alpha_u, alpha_r) of the previous step
        ("alpha2_prev", "f8", (3,)),  # (alpha_u2, alpha_p, alpha_w)
        ("alpha1_f", "f8", (2, 2)),  # command filters of (alpha_u, alpha_r): value, rate
        ("alpha2_f", "f8", (3, 2)),  # of (alpha_u2, alpha_p, alpha_w)
        ("xi", "f8"),  # integral of the along-heading error near the target [m s]
        ("hold_f", "f8"),  # low-passed yaw rate demand of the hold near the target [rad/s]
        ("crab_f", "f8"),  # low-passed heading offset of step 2 [rad]
        ("track_f", "f8"),  # R10: low-passed turn of step 2's heading after the current [rad]
        # what it is given this step (core.hooks.OBS), as the laws name it
        ("y", "f8", (12,)),
        ("eps", "f8"),
        ("gamma", "f8"),
        ("V_hat", "f8"),
        ("psi_w_hat", "f8"),
        ("nu_c_hat", "f8", (3,)),
        ("e", "f8", (3,)),
        ("psi_ref", "f8"),
        ("unseen", "f8"),
        ("waited", "f8"),
        ("nav_P", "f8", (2, 2)),  # the navigation filter's variances of x and y, diagonal
        # what the laws write this step
        ("tau_cmd", "f8", (4,)),
        ("alpha1", "f8", (2,)),
        ("z1", "f8", (2,)),
        ("alpha2", "f8", (3,)),
        ("z2", "f8", (3,)),
        ("theta_dot", "f8", (6,)),
        ("theta_v_dot", "f8", (8,)),
        ("alpha2_dot", "f8", (3,)),
        ("z_hold", "f8"),  # given: the depth step 1 holds (sec. 7's search may lower it) [m]
        ("gate_open", "f8"),  # R15: 1 once this descent's gate has opened
        ("gate_ms", "f8"),  # R15: mean square ground speed, low-passed [m^2/s^2]
        ("xi_w", "f8"),  # R14: the integrated heave speed shortfall of the last centimetres [m]
    ]
)
if BUILTIN_PARAMS.itemsize > 8 * MAX_PARAMS or BUILTIN_STATE.itemsize > 8 * MAX_STATE:
    raise ImportError("the built-in controllers' records must fit a plugin's arrays")
