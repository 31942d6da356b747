"""The records the compiled core works on: per-case constants, the loop state, one step's signals.
Each a numpy structured dtype, so that a case's numbers travel into the compiled loop as one
typed record and a batch of cases is one array. Units follow model.md; angles in radians."""

from __future__ import annotations

import numpy as np

from dockctl.limits import (
    CAL_CONTRASTS,
    CAL_SIDES,
    CHANNELS_KEPT,
    MAX_MARKERS,
    MAX_OUTAGES,
    MAX_PARAMS,
    MAX_STATE,
    MAX_THRUSTERS,
    MAX_WAVES,
    N_OPTICS,
    PMAX,
    USBL_MAX_DELAY_STEPS,
    Abort,
    Outcome,
)

NOISE_CHUNK = 256  # steps of measurement noise drawn at once (model.md sec. 3)

# Mission phases, step modes and outcomes are small integers inside the loop.
PREDOCK, DOCKING, DONE = 1, 2, 3
BOTH, PREDOCK_ONLY, DOCKING_ONLY = 0, 1, 2
STEP_MODES = {"both": BOTH, "predock": PREDOCK_ONLY, "docking": DOCKING_ONLY}
(RUNNING, DOCKED, POSITIONED, TIMEOUT, TARGET_LOST, DIVERGED, MISSED, HARD, TILTED, TUMBLED) = (
    int(o) for o in Outcome
)
PAPER, ROBUST, PLUGIN = 0, 1, 2  # controller variants: core.builtin's two, or a plugin
VARIANTS = {"paper": PAPER, "robust": ROBUST}
# a plugin's arrays (core.hooks): its observations, the nominal vehicle, its parameters and
# its own state; and the state offsets of the channels it keeps (CHANNELS_KEPT)
N_OBS, N_NOMINAL = 38, 18
# Navigation modes (core.phases.measure): the truth plus white noise, the truth, the filter.
NAV_WHITE, NAV_IDEAL, NAV_FILTERED = 0, 1, 2
NAV_MODES = {"white": NAV_WHITE, "ideal": NAV_IDEAL, "filtered": NAV_FILTERED}
NAV_HISTORY = USBL_MAX_DELAY_STEPS  # steps of position estimates kept for delayed fixes
# the last sample of each sensor as it arrived (its arrival time first, -1 before the first):
# USBL (t, x, y, age, accepted), DVL (t, u, v, w, accepted), depth (t, z, accepted), AHRS (t,
# phi, theta, psi), camera frame (t, e_u, e_v, e_w, points used, seen, points rejected); the
# columns of core.channels.SAMPLE_CHANNELS
USBL_S, DVL_S, DEPTH_S, AHRS_S, FRAME_S, N_SAMPLES = 0, 5, 10, 13, 17, 24
USBL, DVL, DEPTH = 0, 1, 2  # the sensors that may fail (dropouts, outliers, the gate)
N_FAILS = 10  # uniform draws a step for them (sim.navigation's FAILS stream; core.navfilter)
# and for the camera's (CAMERA_FAILS): the frame's loss, then each pattern point's hiding (or,
# in attenuating water, its detection); then (CAMERA_OUTLIERS) each point's being an outlier,
# and the direction it is displaced in
FRAME_FAIL = N_FAILS
POINT_OUTLIER = FRAME_FAIL + 1 + PMAX
N_DRAWS = POINT_OUTLIER + 2 * PMAX  # the columns of a step's failure draws
# why a descent was abandoned (R11; limits.ABORT_REASONS names them)
ABORT_LOST, ABORT_OFFSET, ABORT_TILT, ABORT_PLUGIN = (int(a) for a in Abort if a)

CONSTANTS = np.dtype(
    [
        # time and mission (sec. 7)
        ("dt", "f8"),  # control and integration step [s]
        ("n_steps", "i8"),  # steps before the time limit
        ("steps_mode", "i8"),  # BOTH, PREDOCK_ONLY or DOCKING_ONLY
        ("predock_hold", "b1"),  # step 1 only: hold until the time limit
        ("variant", "i8"),  # controller variant (VARIANTS, or PLUGIN)
        ("ctl_params", "f8", (MAX_PARAMS,)),  # a plugin's parameters, in its model's order
        ("ctl_nominal", "f8", (N_NOMINAL,)),  # the nominal vehicle (core.hooks.NOMINAL)
        ("ctl_channels", "i8", (len(CHANNELS_KEPT),)),  # their offsets in its state, or -1
        # truth plant (sec. 2)
        ("M", "f8", (6, 6)),  # total mass M_RB + M_A
        ("M_inv", "f8", (6, 6)),
        ("D", "f8", (6,)),  # diagonal linear damping
        ("Dq", "f8", (6,)),  # diagonal quadratic damping, D_q |nu| nu
        ("zg_W", "f8"),  # z_g W [N m]
        ("tau_max", "f8", (4,)),  # |tau_u|, |tau_w|, |tau_p|, |tau_r| bounds [N, N m]
        ("k_pitch", "f8", (2,)),  # R17's pitch hold: stiffness, damping (0, 0: none)
        ("k_sway", "f8"),  # and its sway damping (0: none) [N s/m]
        ("k_sway_offset", "f8"),  # step 2's sway speed demand per lateral offset [1/s]
        ("tau_held_max", "f8", (2,)),  # their bounds, sway [N] and pitch [N m]
        ("m_zg", "f8"),  # m z_g of the nominal vehicle, known to the step-2 law [kg m]
        ("Dq_nom", "f8", (6,)),  # the nominal quadratic damping, a known term of the laws
        ("zgW_nom", "f8"),  # its (z_g - z_b) W, the restoring moment that law cancels [N m]
        # thrusters (sec. 2.2), used when thr_on
        ("thr_on", "b1"),
        ("n_thr", "i8"),
        ("thr_B", "f8", (6, MAX_THRUSTERS)),  # allocation matrix
        (
            "thr_pinv",
            "f8",
            (MAX_THRUSTERS, 4),
        ),  # pseudo-inverse of its surge, heave, roll, yaw rows
        ("thr_fwd", "f8", (MAX_THRUSTERS,)),  # forward and reverse limits [N]
        ("thr_rev", "f8", (MAX_THRUSTERS,)),
        ("thr_deadband", "f8", (MAX_THRUSTERS,)),  # [N]
        ("thr_eff", "f8", (MAX_THRUSTERS,)),
        ("thr_pinv_held", "f8", (MAX_THRUSTERS, 2)),  # the sway and pitch columns, for R17
        ("thr_supply", "f8", (2,)),  # thrust at the supply voltage over the rated, fwd and rev
        ("thr_tau", "f8"),  # first-order time constant [s], 0 for none
        ("fault_thr", "i8"),  # the thruster a fault weakens (from 0), -1 for none
        ("fault_eff", "f8"),  # its efficiency during the fault
        ("fault_window", "f8", (2,)),  # [start, end) [s]
        ("v_c_n", "f8", (3,)),  # current in NED [m/s], the mean at the start
        # the current's variation (sec. 2.1)
        ("cur_varies", "b1"),  # any of the three below: else v_c_n at all times
        ("cur_mean", "f8", (2,)),  # speed [m/s], direction [rad]
        ("cur_tau", "f8"),  # Gauss-Markov correlation time [s]
        ("cur_sigma", "f8", (2,)),  # its stationary standard deviations [m/s, rad]
        ("cur_step_t", "f8"),  # time of the step of the mean [s], inf for none
        ("cur_step", "f8", (2,)),  # its change of speed and direction
        ("cur_exponent", "f8"),  # of the power-law profile, 0 for uniform
        ("cur_h", "f8", (2,)),  # its reference height, the platform's, above the seabed [m]
        # the waves (sec. 2.3): a JONSWAP sea drawn per case (sim.waves) into s.wave
        ("wave_n", "i8"),  # components, 0 for no waves
        ("wave_h", "f8"),  # water depth h, the seabed's [m]
        ("wave_every", "i8"),  # control steps between evaluations of the kinematics
        ("wave_sea", "f8", (5,)),  # H_s [m], T_p [s], gamma, mean direction [rad], spreading s
        ("theta_true", "f8", (6,)),  # reduced model (12) of the truth, for the record
        ("theta_v_true", "f8", (8,)),  # reduced model (13) of the truth
        # platform (sec. 4, 5)
        ("platform", "f8", (3,)),  # centre of the platform surface, NED [m]
        ("Z_r", "f8"),  # DP-plane height above it [m]
        ("z_dp", "f8"),  # depth of the DP plane [m]
        # initial values
        ("x0", "f8", (12,)),  # eta, nu_r
        ("theta0", "f8", (6,)),  # theta^(0)
        ("theta_v0", "f8", (8,)),  # theta^_v(0)
        ("v_w0", "f8", (2,)),  # v^_w(0) [m/s]
        # observer (19)
        ("k_ox1", "f8"),
        ("k_oy1", "f8"),
        ("k_ox2", "f8"),
        ("k_oy2", "f8"),
        # step 1 (20), (25), (28) and the auxiliary loops
        ("k_u", "f8"),
        ("k_r", "f8"),
        ("k_tu", "f8"),
        ("k_tr", "f8"),
        ("Gamma", "f8", (6,)),
        ("k_z", "f8"),
        ("k_w", "f8"),
        ("k_phi", "f8"),
        ("k_p", "f8"),
        # step 2 (31), (38), (39) and the yaw hold
        ("k_eu", "f8"),
        ("k_ev", "f8"),
        ("k_ew", "f8"),
        ("k_tu2", "f8"),
        ("k_tw", "f8"),
        ("k_tp", "f8"),
        ("w_0", "f8"),
        ("Gamma_v", "f8", (8,)),
        ("k_psi", "f8"),
        ("k_rr", "f8"),
        # the robust variant (docs/robust.md)
        ("u_max", "f8"),  # R1: bound of alpha_u [m/s]
        ("omega_f", "f8"),  # R2: command filter natural frequency [rad/s]
        ("eps_floor", "f8"),  # R3 [m]
        ("alpha_r_max", "f8"),  # R3 [rad/s]
        ("eps_near", "f8"),  # R3 [m]
        ("k_x", "f8"),  # R3 [1/s]
        ("k_i", "f8"),  # R3 [1/s^2]
        ("k_lat", "f8"),  # R3 [1/s]
        ("k_hold", "f8"),  # R3 [1/s]
        ("hold_time", "f8"),  # R3, R7 [s]
        ("track_current", "b1"),  # R10
        ("max_attempts", "i8"),  # R11: descents a mission may start
        ("abort_height", "f8"),  # R11: the offset and tilt rules hold below it [m]
        ("abort_offset", "f8"),  # R11 [m], inf for none
        ("abort_tilt", "f8"),  # R11 [rad], inf for none
        ("theta_lo", "f8", (6,)),  # R4: projection bounds of theta^
        ("theta_hi", "f8", (6,)),
        ("theta_v_lo", "f8", (8,)),  # and of theta^_v
        ("theta_v_hi", "f8", (8,)),
        ("h_floor", "f8"),  # R5 [m]
        ("level_height", "f8"),  # R5 [m]
        ("phi_max", "f8"),  # R5 [rad]
        ("k_roll", "f8"),  # R5 [1/s]
        ("switch_r_max", "f8"),  # R6 [rad/s]
        ("switch_v_max", "f8"),  # R6 [m/s]
        ("switch_eps_max", "f8"),  # R6 [m]
        ("switch_wait", "f8"),  # R6 [s], inf for no relaxing
        ("k_crab", "f8", (2,)),  # R7's gain [1/s], R12's lead [s]
        ("k_roll_lat", "f8"),  # R8 [rad/m]
        ("munk_uw", "f8"),  # R13: U_crit^2 sin(descent_pitch), bound of u w [m^2/s^2]
        ("current_from_filter", "b1"),  # R9
        ("cur_smooth_tau", "f8"),  # R16: the low-pass of a weak current [s], 0: none
        ("td_gate", "f8", (6,)),  # R15: height (0: none), offset, speed, averaging, descent, u w
        ("u_quiet", "f8"),  # R1: bound of alpha_u while pitch is quiet [m/s]
        # navigation (sec. 3)
        ("nav_mode", "i8"),  # NAV_MODES
        ("nav_sigma", "f8", (12,)),  # white noise per measured channel
        # sensors of the filtered mode: a sample every *_every steps, noise sigma (1 std.)
        ("usbl_every", "i8"),
        ("usbl_delay", "i8"),  # steps between a fix's time and its arrival
        ("usbl_sigma", "f8"),  # [m]
        ("dvl_every", "i8"),
        ("dvl_sigma", "f8"),  # [m/s]
        ("depth_every", "i8"),
        ("depth_sigma", "f8"),  # [m]
        ("ahrs_every", "i8"),
        ("ahrs_sigma", "f8", (3,)),  # roll, pitch, heading [rad]
        ("heading_bias_sigma", "f8"),  # of the per-case AHRS heading bias [rad]
        ("gyro_every", "i8"),
        ("gyro_sigma", "f8"),  # [rad/s]
        ("nav_m", "f8", (3,)),  # the filter's model: nominal m_u, m_v, m_w [kg]
        ("nav_d", "f8", (3,)),  # nominal d_u, d_v, d_w [N s/m]
        ("nav_dq", "f8", (3,)),  # and its quadratic damping [N s^2/m^2]
        ("nav_q_current", "f8"),  # the current's random walk [(m/s)^2/s]
        ("kf_sigma", "f8", (3,)),  # the filter's own USBL, DVL, depth noise (not the truth's)
        # sensors that fail (by USBL, DVL, DEPTH), and the filter's innovation gate
        ("fails_on", "b1"),  # any dropout or outlier: the FAILS stream is drawn
        ("drop_p", "f8", (3,)),  # chance a sample is lost
        ("drop_windows", "f8", (3, MAX_OUTAGES + 1, 2)),  # outages [start, end) [s], a fault's
        ("n_drop_windows", "i8", (3,)),
        ("outlier_p", "f8", (3,)),  # chance a sample is an outlier
        ("outlier_size", "f8", (3,)),  # its magnitude [m, m/s, m]
        ("gate", "f8", (3,)),  # chi-square quantile of 2, 3 and 1 dof (USBL, DVL, depth), or inf
        ("cam_outages", "f8", (MAX_OUTAGES + 1, 2)),  # camera blackouts [start, end) [s], a fault's
        ("n_cam_outages", "i8"),
        # camera (sec. 6)
        ("cam_enabled", "b1"),  # false: the geometric e of the true pose
        ("dead_reckoning", "b1"),
        ("f", "f8"),  # focal length [px]
        ("centre", "f8", (2,)),  # principal point [px]
        ("size", "f8", (2,)),  # width, height [px]
        ("n_points", "i8"),  # pattern points
        ("pattern", "f8", (PMAX, 2)),  # in the platform plane, platform-centred [m]
        ("pixel_noise", "f8"),  # [px]
        ("frame_loss", "f8"),  # chance a frame is lost
        ("hide_p", "f8"),  # chance a point is hidden in a frame
        ("cam_fails_on", "b1"),  # either, attenuating water, or ransac: CAMERA_FAILS drawn
        ("water_c", "f8"),  # beam attenuation c [1/m] (sec. 6.1); 0: every point detected
        ("det_contrast", "f8"),  # C_0
        ("det_threshold", "f8"),  # C_t
        ("det_noise", "f8"),  # sigma_C
        ("det_calibrated", "b1"),  # a marker found as the pattern's calibration says (6.4)
        ("det_sides", "f8", (CAL_SIDES + 1,)),  # its bins' edges: apparent side [px]
        ("det_contrasts", "f8", (CAL_CONTRASTS + 1,)),  # and contrast
        ("det_found", "f8", (CAL_SIDES, CAL_CONTRASTS)),  # the share found in each bin
        ("det_pixel_noise", "f8"),  # its corners' noise, in place of pixel_noise [px]
        ("point_outlier_p", "f8"),  # chance a detected point is an outlier
        ("point_outlier_px", "f8"),  # its displacement [px]
        ("ransac", "b1"),  # the robust fit (sec. 6.2)
        ("inlier_px", "f8"),
        ("occlusion_fraction", "f8"),  # share of the pattern hidden for the whole case
        ("frame_every", "i8"),  # a camera frame every this many control steps
        ("cam_rendered", "b1"),  # frames drawn and read by the camera hook (sec. 6.4)
        ("optics", "f8", (N_OPTICS,)),  # its optics (vision.render.OPTICS)
        ("markers", "f8", (MAX_MARKERS, 4)),  # id, x, y, side [m] a marker (sec. 6.3)
        ("n_markers", "i8"),
        ("marker_family", "i8"),  # campaign.markers.FAMILIES
        ("frame_log_every", "i8"),  # a logged case keeps every this many frames' images
        ("record_every", "i8"),  # a record row every this many control steps
        # switching and touchdown (sec. 7)
        ("eps_switch", "f8"),
        ("heading_tol", "f8"),
        ("min_current", "f8"),
        ("settle", "f8"),
        ("max_offset", "f8"),
        ("max_speed", "f8"),
        ("max_hspeed", "f8"),  # horizontal, at touchdown; inf for no limit
        ("max_tilt", "f8"),
        ("blind_height", "f8"),
        ("lost_timeout", "f8"),
        ("max_attitude", "f8"),  # safety envelope on |phi|, |theta|; inf for none [rad]
        ("search", "f8", (3,)),  # search descent: wait [s] (inf: none), step, floor height [m]
    ],
    align=True,
)

STATE = np.dtype(
    [
        ("k", "i8"),  # the step about to run; t = k dt
        # truth (sec. 2)
        ("x", "f8", (12,)),  # eta = [x, y, z, phi, theta, psi], nu_r = [u_r, v_r, w, p, q, r]
        # estimators (sec. 4, 5)
        ("x_hat", "f8"),  # observer (19) position [m]
        ("y_hat", "f8"),
        ("v_wx", "f8"),  # estimated current, NED [m/s]
        ("v_wy", "f8"),
        ("theta", "f8", (6,)),  # theta^
        ("theta_v", "f8", (8,)),  # theta^_v
        ("occluded", "u1", (PMAX,)),  # 1 where hidden for the whole case (camera.occlusion)
        ("attempts", "i8"),  # R11: descents started
        ("abort_reason", "i8"),  # R11: why the last descent was abandoned (ABORT_*), 0 for none
        ("ctl_x", "f8", (MAX_STATE,)),  # a plugin's own state
        ("ctl_error", "i8"),  # the status of a plugin's hook that failed, 0 for none
        ("ctl_hook", "i8"),  # which hook (1 step-1 law, 2 step-2 law, 3 switch, 4 abort)
        ("fresh1", "b1"),  # first step of step 1: alpha_dot = 0
        ("fresh2", "b1"),
        # mission phase (sec. 7)
        ("phase", "i8"),  # PREDOCK, DOCKING or DONE
        ("settle", "f8"),  # time the switch condition has held [s]
        ("z_hold", "f8"),  # the depth step 1 holds: the DP plane's, or the search's [m]
        ("search_t", "f8"),  # time near the target without a sighting, at this depth [s]
        ("waited", "f8"),  # time sec. 7's condition has held in all, without R6's [s]
        ("psi_ref", "f8"),  # heading of F_r [rad]
        ("k2_start", "i8"),  # step at which step 2 began
        ("positioned_t", "f8"),  # first time the switch condition held [s], NaN before
        ("switch_t", "f8"),  # [s], NaN when step 2 was not reached from step 1
        ("ref_uv", "f8", (PMAX, 2)),  # vision (sec. 6): the reference image [px]
        ("ref_vis", "u1", (PMAX,)),  # 1 where visible
        ("e", "f8", (3,)),  # visual error in use (measured or dead-reckoned) [m]
        ("e_dot", "f8", (3,)),  # its rate, for the prediction to the next step [m/s]
        ("unseen", "f8"),  # time the target has not been seen [s]
        ("seen", "b1"),
        ("lost_frame", "b1"),  # this step had a frame that did not see the target
        ("max_roll", "f8"),  # max |wrap(phi)| [rad]
        ("max_pitch", "f8"),  # max |theta| [rad]
        ("max_lat", "f8"),  # lateral deviation from the start-target line [m]
        ("start_xy", "f8", (2,)),
        ("line_dir", "f8", (2,)),  # unit vector start -> platform, 0 when they coincide
        ("sat_steps", "f8", (4,)),  # control steps with |command| > bound
        ("peak", "f8", (4,)),  # max |command|
        ("thr_sat_steps", "f8", (MAX_THRUSTERS,)),  # control steps a thruster was at its limit
        ("thr_peak", "f8", (MAX_THRUSTERS,)),  # max |thrust| its allocation asked [N]
        ("ctl_steps", "f8"),
        ("energy", "f8"),  # propulsive energy so far [J]
        ("td_t", "f8"),  # touchdown time [s]
        ("td_offset", "f8"),  # [m]
        ("td_speed", "f8"),  # vertical [m/s]
        ("td_hspeed", "f8"),  # horizontal, over ground [m/s]
        ("end_t", "f8"),  # [s]
        ("outcome", "i8"),
        ("diverged_step", "i8"),  # -1 unless diverged
        ("n_rec", "i8"),  # record rows written
        ("heading_bias", "f8"),  # navigation filter (core.navfilter): the AHRS's, drawn [rad]
        ("first_fix", "f8", (2,)),  # the USBL fix the filter starts from [m]
        ("nav_X", "f8", (9,)),  # x, y, z, u_r, v_r, w, current north, east, heading bias
        ("nav_P", "f8", (9, 9)),  # its covariance
        ("nav_att", "f8", (3,)),  # attitude estimate phi, theta, psi [rad]
        ("nav_rate", "f8", (3,)),  # last gyro sample p, q, r [rad/s]
        ("nav_hist", "f8", (NAV_HISTORY, 2)),  # estimated x, y of recent steps [m]
        ("true_hist", "f8", (NAV_HISTORY, 2)),  # true x, y of recent steps: what USBL saw
        ("samples", "f8", (N_SAMPLES,)),  # the sensors' last samples, as they arrived
        ("cur_dev", "f8", (2,)),  # the sea (sec. 2.1): deviation of speed and direction
        ("v_c", "f8", (3,)),  # current at the vehicle this step, NED [m/s]
        ("cur_slow", "f8", (2, 2)),  # R16: the current estimate low-passed, two stages
        # the sea's components (sec. 2.3): omega, k, a, cos and sin of the direction, phase,
        # exp(-2 k h); and at the last evaluation the water's velocity and acceleration (NED),
        # its pressure head and rate, the time
        ("wave", "f8", (7, MAX_WAVES)),
        ("wave_now", "f8", (9,)),
        ("thrust", "f8", (MAX_THRUSTERS,)),  # each thruster's thrust [N]
    ],
    align=True,
)

SIGNALS = np.dtype(
    [
        ("y", "f8", (12,)),  # measured eta, nu_r
        ("R_m", "f8", (3, 3)),  # rotation of the measured attitude
        ("R_true", "f8", (3, 3)),  # rotation of the true attitude (the camera's)
        ("V_hat", "f8"),  # (V^_w, psi^_w) at the start of the step
        ("psi_w_hat", "f8"),
        ("nu_c_hat", "f8", (3,)),  # estimated current in the body frame [m/s]
        ("eps", "f8"),
        ("gamma", "f8"),
        ("alpha1", "f8", (2,)),  # (alpha_u, alpha_r)
        ("z1", "f8", (2,)),  # (z_u, z_r)
        ("alpha2", "f8", (3,)),  # (alpha_u2, alpha_p, alpha_w)
        ("z2", "f8", (3,)),  # (z_u2, z_p, z_w)
        ("tau_cmd", "f8", (4,)),  # commanded (tau_u, tau_w, tau_p, tau_r)
        ("ctl_obs", "f8", (N_OBS,)),  # what a plugin is given (core.hooks.OBS)
        ("ctl_tau", "f8", (4,)),  # what its law returned
        ("tau", "f8", (4,)),  # applied (saturated)
        ("tau_nav", "f8", (4,)),  # what the vehicle expects its thrusters give (no fault)
        ("saturated", "f8", (4,)),  # 1 where |commanded| > bound
        ("tau_held", "f8", (2,)),  # R17's sway force and pitch moment this step
        ("n_vis", "f8"),  # points this step's frame detected and used
        ("n_rejected", "f8"),  # detected points the robust fit rejected
        ("weight", "f8", (PMAX,)),  # each point's weight in the fit (sec. 6.1)
        ("residual", "f8"),  # reprojection RMS of this step's fit [px]
        ("uv", "f8", (PMAX, 2)),  # this frame's pixels
        ("vis", "u1", (PMAX,)),
        ("rk4", "f8", (6, 12)),  # RK4 stages and trial state
        ("thr_work", "f8", (4, MAX_THRUSTERS)),  # the allocation's thrusts (core.thrusters)
        ("x_new", "f8", (12,)),
    ],
    align=True,
)
