"""The mission's loop (model.md sec. 7): one control step, the steps of a chunk, the
recorded row, and the entry points Python calls (sim.mission drives them)."""

from __future__ import annotations

import math

import numpy as np

from dockctl.limits import DOCKING_PARAMS, MAX_THRUSTERS, PREDOCK_PARAMS
from dockctl.sim.core import phases, sea, thrusters
from dockctl.sim.core.channels import CHANNEL_NAMES, SAMPLE_CHANNELS
from dockctl.sim.core.control import control
from dockctl.sim.core.frames import rot_zyx
from dockctl.sim.core.jit import njit
from dockctl.sim.core.layout import DONE, NAV_FILTERED, NOISE_CHUNK
from dockctl.sim.core.vehicle import ACTUATORS


@njit
def step(c, s, sig, nav, pixels, current, fails, rec: np.ndarray, h) -> None:
    """One control step of the mission, phase by phase (see core.phases); h: a plugin's
    hooks (core.hooks)."""
    record = rec.shape[0] > 0
    sea.advance(c, s, current)
    phases.measure(c, s, sig, nav, fails)
    phases.switch(c, s, sig, fails, h)
    if s.phase == DONE:
        return  # positioned: step 1 alone ends as soon as the switch condition holds
    phases.see(c, s, sig, pixels, fails, record, h)
    phases.abandon(c, s, sig, h)
    control(c, s, sig, h)
    thrusters.actuate(c, s, sig)
    phases.estimate(c, s, sig)
    phases.accumulate(c, s, sig)
    if record and s.k % c.record_every == 0:
        record_row(c, s, sig, s.k * c.dt, sig.R_true, rec)
    z_old = s.x[2]
    if phases.advance(c, s, sig):
        phases.judge(c, s, z_old)
    if record and s.phase == DONE:
        R = np.empty((3, 3))
        rot_zyx(s.x[3], s.x[4], s.x[5], R)
        record_row(c, s, sig, s.end_t, R, rec)


@njit
def run_steps(c, s, sig, nav, pixels, current, fails, k_end: int, rec, h) -> None:
    """Steps from s.k until k_end or the mission's end. nav (rows, 12), pixels (rows, PMAX,
    2), current (rows, 2) and fails (rows, N_FAILS) are the noise of the chunk that holds the
    steps, a row a step from the chunk's first up to k_end at least (or empty)."""
    no_nav, no_pixels = np.empty(0), np.empty((0, 2))
    while s.k < k_end and s.phase != DONE:
        j = s.k % NOISE_CHUNK
        step(
            c,
            s,
            sig,
            nav[j] if nav.shape[0] else no_nav,
            pixels[j] if pixels.shape[0] else no_pixels,
            current[j] if current.shape[0] else no_nav,
            fails[j] if fails.shape[0] else no_nav,
            rec,
            h,
        )
        s.k += 1


def _columns(*names: str) -> int:
    """The first record column of names, which CHANNELS holds in this order."""
    j = CHANNEL_NAMES.index(names[0])
    if CHANNEL_NAMES[j : j + len(names)] != names:
        raise ImportError(f"CHANNELS does not hold {names} in order")
    return j


# Where record_row writes each signal: columns of the channel table (core.channels.CHANNELS).
_T = _columns("t", "phase", "attempt", "abort_reason")
_ETA = _columns("x", "y", "z", "phi", "theta", "psi", "u_r", "v_r", "w", "p", "q", "r")
_NU_G = _columns("u_g", "v_g", "w_g")
_V_C = _columns("v_cx", "v_cy")
_TAU_CMD = _columns(*(f"{a}_cmd" for a in ACTUATORS))
_TAU = _columns(*ACTUATORS)
_SAT = _columns(*(f"{a}_saturated" for a in ACTUATORS))
_THRUST = _columns(*(f"thrust_{j + 1}" for j in range(MAX_THRUSTERS)))
_PREDOCK = _columns("eps", "gamma", "alpha_u", "alpha_r", "z_u", "z_r")
_OBSERVER = _columns("x_hat", "y_hat", "v_wx_hat", "v_wy_hat", "V_w_hat", "psi_w_hat")
_THETA = _columns(*(f"theta_hat_{p}" for p in PREDOCK_PARAMS))
_THETA_V = _columns(*(f"theta_v_hat_{p}" for p in DOCKING_PARAMS))
_DOCKING = _columns("e_u", "e_v", "e_w", "alpha_u2", "alpha_p", "alpha_w", "z_u2", "z_p", "z_w")
_CAMERA = _columns("target_seen", "visible_points", "residual_px")
_NAV = _columns("nav_x", "nav_y", "nav_z", "nav_phi", "nav_theta", "nav_psi")
_NAV_SD = _columns("nav_sd_x", "nav_sd_y", "nav_sd_z", "nav_sd_u_r", "nav_sd_v_r", "nav_sd_w")
_BIAS = _columns("nav_sd_heading_bias", "nav_heading_bias", "heading_bias")
_SAMPLES = _columns(*SAMPLE_CHANNELS)


@njit
def record_row(c, s, sig, t: float, R: np.ndarray, rec: np.ndarray) -> None:
    """One row of CHANNELS: the state x(t), this step's signals and the estimates."""
    row = rec[s.n_rec]
    s.n_rec += 1
    row[_T], row[_T + 1], row[_T + 2], row[_T + 3] = t, s.phase, s.attempts, s.abort_reason
    row[_ETA : _ETA + 12] = s.x
    for j in range(3):
        row[_NU_G + j] = sea.ground_velocity(c, s, R, j)
    row[_V_C], row[_V_C + 1] = s.v_c[0], s.v_c[1]
    row[_TAU_CMD : _TAU_CMD + 4], row[_TAU : _TAU + 4] = sig.tau_cmd, sig.tau
    row[_SAT : _SAT + 4] = sig.saturated
    row[_THRUST : _THRUST + MAX_THRUSTERS] = s.thrust
    p = _PREDOCK
    row[p], row[p + 1] = sig.eps, sig.gamma
    row[p + 2 : p + 4], row[p + 4 : p + 6] = sig.alpha1, sig.z1
    o = _OBSERVER
    row[o], row[o + 1], row[o + 2], row[o + 3] = s.x_hat, s.y_hat, s.v_wx, s.v_wy
    row[o + 4], row[o + 5] = sig.V_hat, sig.psi_w_hat
    row[_THETA : _THETA + 6], row[_THETA_V : _THETA_V + 8] = s.theta, s.theta_v
    d = _DOCKING
    row[d : d + 3], row[d + 3 : d + 6], row[d + 6 : d + 9] = s.e, sig.alpha2, sig.z2
    row[_CAMERA], row[_CAMERA + 1], row[_CAMERA + 2] = s.seen, sig.n_vis, sig.residual
    row[_NAV : _NAV + 9] = sig.y[:9]
    if c.nav_mode == NAV_FILTERED:  # the filter's state X and covariance P (core.navfilter)
        row[_NAV + 9], row[_NAV + 10] = s.nav_X[6], s.nav_X[7]
        for i in range(8):
            row[_NAV_SD + i] = math.sqrt(max(s.nav_P[i, i], 0.0))
        row[_BIAS], row[_BIAS + 1] = math.sqrt(max(s.nav_P[8, 8], 0.0)), s.nav_X[8]
    row[_BIAS + 2] = s.heading_bias
    row[_SAMPLES : _SAMPLES + len(SAMPLE_CHANNELS)] = s.samples


# The entry points from Python take one-record arrays, not records: numba checks a record
# argument's type at every call (46 us), an array's in one (1 us).


@njit
def start(cs, ss) -> None:
    phases.start(cs[0], ss[0])


@njit
def steps(cs, ss, sigs, nav, pixels, current, fails, k_end: int, rec, h) -> None:
    run_steps(cs[0], ss[0], sigs[0], nav, pixels, current, fails, k_end, rec, h)


@njit
def may_switch_within(cs, ss, n: int) -> bool:
    return phases.may_switch_within(cs[0], ss[0], n)


ENTRY_POINTS = (start, steps, may_switch_within)  # what Python calls of the core
