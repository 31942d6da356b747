"""The phases of one control step, in the order of the physics (model.md secs. 2-7).

measure (sec. 3) -> switch (sec. 7) -> see (secs. 5, 6) -> control (secs. 4, 5: the
controller's hooks, core.control) -> actuate (sec. 2) -> estimate (sec. 4 observer (19), sec.
5 e_dot) -> accumulate -> advance (sec. 2, RK4) -> judge (sec. 7). c is the case's constants record,
s its loop state and sig this step's signals (core.layout).
"""

from __future__ import annotations

import math

import numpy as np

from dockctl.sim.core import (
    camera,
    control,
    docking,
    navfilter,
    predock,
    sea,
    thrusters,
    waves,
)
from dockctl.sim.core.frames import rot_zyx, wrap
from dockctl.sim.core.hooks import current_for_laws
from dockctl.sim.core.jit import njit
from dockctl.sim.core.layout import (
    AHRS_S,
    BOTH,
    DEPTH_S,
    DIVERGED,
    DOCKED,
    DOCKING,
    DOCKING_ONLY,
    DONE,
    DVL_S,
    FRAME_S,
    HARD,
    MISSED,
    NAV_FILTERED,
    NAV_HISTORY,
    POSITIONED,
    PREDOCK,
    PREDOCK_ONLY,
    TARGET_LOST,
    TILTED,
    TIMEOUT,
    TUMBLED,
    USBL_S,
)
from dockctl.sim.core.plant import rk4_step
from dockctl.sim.core.vehicle import ACTUATED_DOF

ABSURD_SPEED = 50.0  # |nu_r| component beyond which a case has diverged [m/s, rad/s]
ABSURD_DISTANCE = 1e4  # distance from the platform beyond which a case has diverged [m]
# The ZYX Euler kinematics is singular at 90 deg of pitch: a vehicle pitched that far has
# tumbled, and its trajectory from there on depends on round-off, not on the model [rad].
ABSURD_PITCH = 0.5 * math.pi
SETTLE_TOL = 1e-9  # the switch condition has held long enough within this [s]


@njit
def start(c, s) -> None:
    """The state at t = 0 (sec. 7): step 1 on the DP plane, or step 2 at the given offset."""
    s.k = 0
    s.x[:] = c.x0
    s.x_hat, s.y_hat, s.v_wx, s.v_wy = c.x0[0], c.x0[1], c.v_w0[0], c.v_w0[1]
    s.theta[:] = c.theta0
    s.theta_v[:] = c.theta_v0
    s.psi_ref = c.x0[5]
    s.z_hold, s.search_t = c.z_dp, 0.0
    s.positioned_t, s.switch_t = np.nan, np.nan  # events that have not happened
    s.td_t, s.td_offset, s.td_speed = np.nan, np.nan, np.nan
    s.diverged_step = -1
    s.start_xy[0], s.start_xy[1] = c.x0[0], c.x0[1]
    d0, d1 = c.platform[0] - c.x0[0], c.platform[1] - c.x0[1]
    line_len = math.hypot(d0, d1)
    if line_len > 0:
        s.line_dir[0], s.line_dir[1] = d0 / line_len, d1 / line_len
    if c.steps_mode == DOCKING_ONLY:
        s.phase, s.fresh2 = DOCKING, True
        reference_image(c, s)
    else:
        s.phase, s.fresh1 = PREDOCK, True
    s.samples[:] = 0.0
    for j in (USBL_S, DVL_S, DEPTH_S, AHRS_S, FRAME_S):
        s.samples[j] = -1.0  # no sample yet
    sea.start(c, s)
    if c.nav_mode == NAV_FILTERED:
        navfilter.start(c, s)
    accumulate_state(s)


@njit
def reference_image(c, s) -> None:
    """Pattern pixels seen from F_r: level, on the DP plane above the platform, heading psi_ref."""
    R = np.empty((3, 3))
    rot_zyx(0.0, 0.0, s.psi_ref, R)
    pos = np.array([c.platform[0], c.platform[1], c.z_dp])
    camera.project(c, R, pos, s.ref_uv, s.ref_vis)


@njit
def measure(c, s, sig, nav: np.ndarray, fails: np.ndarray) -> None:
    """Navigation (sec. 3): the measured state y, its rotation, the current estimate (V^_w,
    psi^_w) and, by the full measured attitude, the estimated current in the body frame.

    nav is this step's unit navigation noise (empty without noise): white noise on every
    channel, or the noise of the sensors of the filtered mode (core.navfilter); fails this
    step's failure draws (sim.navigation.Noise.fails; empty without any)."""
    if nav.shape[0]:
        rot_zyx(s.x[3], s.x[4], s.x[5], sig.R_true)  # the camera sees the world
    if c.nav_mode == NAV_FILTERED:
        j = s.k % NAV_HISTORY
        s.true_hist[j, 0], s.true_hist[j, 1] = s.x[0], s.x[1]
        navfilter.measure(c, s, sig, nav, fails)
    else:
        for i in range(12):
            sig.y[i] = s.x[i] + c.nav_sigma[i] * nav[i] if nav.shape[0] else s.x[i]
        rot_zyx(sig.y[3], sig.y[4], sig.y[5], sig.R_m)
    y = sig.y
    if not nav.shape[0]:
        sig.R_true[:, :] = sig.R_m
    v_wx, v_wy = current_for_laws(c, s)
    sig.V_hat, sig.psi_w_hat = predock.current_estimate(v_wx, v_wy)
    if c.cur_smooth_tau > 0:
        V_slow, psi_slow = slow_current(c, s, v_wx, v_wy)
        if V_slow < 2.0 * c.min_current:
            sig.V_hat, sig.psi_w_hat = V_slow, psi_slow
    for j in range(3):
        sig.nu_c_hat[j] = sig.R_m[0, j] * v_wx + sig.R_m[1, j] * v_wy
    sig.eps, sig.gamma = predock.position_errors(y[0], y[1], y[5], c.platform[0], c.platform[1])


@njit
def slow_current(c, s, v_wx: float, v_wy: float) -> tuple[float, float]:
    """R16: the current estimate through two first-order lags of cur_smooth_tau each (from
    the first estimate at the start), as (V, psi)."""
    if s.k == 0:
        s.cur_slow[0, 0] = s.cur_slow[1, 0] = v_wx
        s.cur_slow[0, 1] = s.cur_slow[1, 1] = v_wy
    b = 1.0 - math.exp(-c.dt / c.cur_smooth_tau)
    for i, v in ((0, v_wx), (1, v_wy)):
        s.cur_slow[0, i] += b * (v - s.cur_slow[0, i])
        s.cur_slow[1, i] += b * (s.cur_slow[0, i] - s.cur_slow[1, i])
    return predock.current_estimate(s.cur_slow[1, 0], s.cur_slow[1, 1])


@njit
def switch(c, s, sig, fails: np.ndarray, h) -> None:
    """Step 1 -> step 2 (sec. 7): target seen, eps < eps_switch and the heading antiparallel
    to the estimated current (skipped under weak current), held for t_settle. Seen is a
    frame's detection as step 2's (camera.sees: frame loss, water, occlusion, blackouts, at
    the frame rate), without its fit."""
    if s.phase != PREDOCK:
        return
    near = sig.eps < c.eps_switch
    if not near:
        s.seen = False
    elif s.k % c.frame_every == 0:  # a frame, whose verdict holds until the next
        s.seen = not blacked_out(c, s) and (not c.cam_enabled or camera.sees(c, s, sig, fails, h))
    search(c, s, near)
    heading_ok = abs(wrap(sig.y[5] - sig.psi_w_hat - math.pi)) < c.heading_tol
    cond = s.seen and near and (heading_ok or sig.V_hat < c.min_current)
    if cond:
        s.waited += c.dt  # near, seen and heading right: the variant's own gate may follow
    cond = cond and control.ready_to_switch(c, s, sig, h)
    s.settle = s.settle + c.dt if cond else 0.0
    if not (cond and s.settle >= c.settle - SETTLE_TOL):
        return
    t = s.k * c.dt
    if math.isnan(s.positioned_t):
        s.positioned_t = t
    if c.steps_mode == PREDOCK_ONLY and not c.predock_hold:
        finish(c, s, POSITIONED, t)
    elif c.steps_mode == BOTH:
        s.phase, s.psi_ref = DOCKING, control.switch_heading(sig)
        s.attempts += 1
        if math.isnan(s.switch_t):
            s.switch_t = t  # the first descent's: the row's switch time
        s.theta_v[:] = c.theta_v0
        s.fresh2, s.k2_start = True, s.k
        reference_image(c, s)


@njit
def search(c, s, near: bool) -> None:
    """Sec. 7's search descent: near the target without a sighting for search[0] seconds,
    step 1's hold depth goes down by search[1] (and its clock starts again), no lower than
    search[2] above the platform; it stays there for the descents that follow."""
    if not near or s.seen or c.steps_mode != BOTH:
        s.search_t = 0.0
        return
    s.search_t += c.dt
    if s.search_t >= c.search[0] - SETTLE_TOL:
        s.z_hold = min(s.z_hold + c.search[1], max(c.platform[2] - c.search[2], c.z_dp))
        s.search_t = 0.0


@njit
def blacked_out(c, s) -> bool:
    """Whether the camera is in one of its outages (camera.outages_s) at this step."""
    return navfilter.in_windows(c.cam_outages, c.n_cam_outages, s.k * c.dt)


@njit
def abandon(c, s, sig, h) -> None:
    """R11: a descent the variant's rule abandons, while attempts are left, goes back to step
    1, whose laws climb to the DP plane and hold there until the switch condition holds
    again (sec. 7); the next descent starts afresh."""
    if s.phase != DOCKING or s.attempts >= c.max_attempts:
        return
    reason = control.abort_reason(c, s, sig, h)
    if reason:
        s.phase, s.fresh1, s.abort_reason = PREDOCK, True, reason
        s.settle = s.waited = s.unseen = 0.0


@njit
def may_switch_within(c, s, steps: int) -> bool:
    """Whether the case can enter step 2 within the next steps (settle grows by dt a step)."""
    return (
        s.phase == PREDOCK
        and c.steps_mode == BOTH
        and s.settle + (steps + 1) * c.dt >= c.settle - SETTLE_TOL
    )


@njit
def see(c, s, sig, pixel_noise: np.ndarray, fails: np.ndarray, with_residual: bool, h) -> None:
    """Step 2's visual error (secs. 5, 6): a camera frame when one is due, else (and when it
    does not see the target) the prediction by e's kinematics, dead reckoning."""
    s.lost_frame = False
    sig.n_vis = sig.residual = sig.n_rejected = 0.0
    if s.phase != DOCKING:
        return
    for i in range(3):
        s.e[i] = 0.0 if s.fresh2 else s.e[i] + c.dt * s.e_dot[i]
    if (s.k - s.k2_start) % c.frame_every:
        s.unseen = s.unseen + c.dt if not s.seen else 0.0  # the lost clock counts time
        return  # between frames the last frame's verdict holds
    if blacked_out(c, s):
        got = False
    elif c.cam_enabled:
        got = camera.frame(c, s, sig, pixel_noise, fails, with_residual, h)
    else:
        docking.geometric_error(c, s.x, sig.R_true, s.e)
        got = True
    s.seen = got
    s.lost_frame = not got
    f = s.samples[FRAME_S : FRAME_S + 7]
    f[0], f[1], f[2], f[3] = s.k * c.dt, s.e[0], s.e[1], s.e[2]
    f[4], f[5], f[6] = sig.n_vis, 1.0 if got else 0.0, sig.n_rejected
    s.unseen = 0.0 if got else s.unseen + c.dt


@njit
def estimate(c, s, sig) -> None:
    """The observer (19) and, in step 2, e's rate for the next step's prediction."""
    y = sig.y
    u, v, w = y[6], y[7], y[8]
    if s.phase == DOCKING:  # the full rotation of nu_r (see predock.observer_step)
        R = sig.R_m
        x_dot_r = R[0, 0] * u + R[0, 1] * v + R[0, 2] * w
        y_dot_r = R[1, 0] * u + R[1, 1] * v + R[1, 2] * w
    else:
        cp, sp = math.cos(y[5]), math.sin(y[5])
        x_dot_r, y_dot_r = u * cp - v * sp, u * sp + v * cp
    predock.observer_step(s, c, y[0], y[1], x_dot_r, y_dot_r)
    if s.phase == DOCKING:
        docking.error_rate(s.e, c.Z_r, y[6:], sig.nu_c_hat, s.e_dot)


@njit
def accumulate(c, s, sig) -> None:
    """This control step's share of the saturation metrics and of the energy."""
    s.ctl_steps += 1.0
    for i in range(4):
        s.sat_steps[i] += sig.saturated[i]
        s.peak[i] = max(s.peak[i], abs(sig.tau_cmd[i]))
    s.energy += c.dt * propulsive_power(c, s, sig)


@njit
def propulsive_power(c, s, sig) -> float:
    """The mechanical power the propulsion puts into the water [W]: each thruster's thrust
    times the water's speed along its axis at it, |f_j B_j . nu_r| (B_j = [d_j; r_j x d_j]),
    or with ideal propulsion each commanded axis's |tau_i nu_i|; braking costs too."""
    nu = s.x[6:12]
    power = 0.0
    if c.thr_on:
        for j in range(c.n_thr):
            along = 0.0
            for i in range(6):
                along += c.thr_B[i, j] * nu[i]
            power += abs(thrusters.efficiency(c, s, j) * s.thrust[j] * along)
    else:
        for i in range(4):
            power += abs(sig.tau[i] * nu[ACTUATED_DOF[i]])
    return power


@njit
def tilt(a: float) -> float:
    """|a| as an angle in [0, pi] (a roll can wind up past pi when the vehicle rolls over)."""
    return abs(a) if abs(a) <= math.pi else abs(wrap(a))


@njit
def accumulate_state(s) -> None:
    """Running maxima over every state of the trajectory: roll and pitch (as angles in
    (-pi, pi]) and lateral deviation from the line from the start to the platform."""
    s.max_roll = max(s.max_roll, tilt(s.x[3]))
    s.max_pitch = max(s.max_pitch, tilt(s.x[4]))
    r0, r1 = s.x[0] - s.start_xy[0], s.x[1] - s.start_xy[1]
    if s.line_dir[0] != 0.0 or s.line_dir[1] != 0.0:
        lat = abs(r0 * s.line_dir[1] - r1 * s.line_dir[0])
    else:
        lat = math.hypot(r0, r1)
    s.max_lat = max(s.max_lat, lat)


@njit
def advance(c, s, sig) -> bool:
    """RK4 over the step (sec. 2) with the applied thrust held. False when the case ends:
    diverged (keeping its last finite state) when the new state is non-finite or absurd,
    tumbled when its roll or pitch leaves the safety envelope."""
    tau6 = sig.rk4[5]  # the thrusters' force, set by actuate, or the bounded command's
    if not c.thr_on:
        tau6[:] = 0.0
        tau6[0], tau6[2], tau6[3], tau6[5] = sig.tau[0], sig.tau[1], sig.tau[2], sig.tau[3]
        tau6[1], tau6[4] = sig.tau_held[0], sig.tau_held[1]
    x_new = sig.x_new
    if c.wave_n:  # the waves' moment on top of the thrust, not into the thrusters' record
        tau6 = tau6.copy()
        waves.froude_krylov_moment(c, s, sig.R_true, tau6)
    rk4_step(s.x, tau6, s.v_c, c, c.dt, sig.rk4, x_new)
    bad = math.hypot(x_new[0] - c.platform[0], x_new[1] - c.platform[1]) > ABSURD_DISTANCE
    bad = bad or not abs(x_new[4]) < ABSURD_PITCH
    for i in range(12):
        bad = bad or not math.isfinite(x_new[i]) or (i >= 6 and abs(x_new[i]) > ABSURD_SPEED)
    if bad:
        s.diverged_step = s.k
        finish(c, s, DIVERGED, s.k * c.dt)
        return False
    s.x[:] = x_new
    accumulate_state(s)
    if max(tilt(x_new[3]), tilt(x_new[4])) > c.max_attitude:
        finish(c, s, TUMBLED, (s.k + 1) * c.dt)  # out of the safety envelope
        return False
    return True


@njit
def judge(c, s, z_old: float) -> None:
    """Touchdown with its verdict, loss of the target, the time limit (sec. 7)."""
    t, z_plat = s.k * c.dt, c.platform[2]
    z = s.x[2]
    if z >= z_plat:
        s.td_t = t + min(max((z_plat - z_old) / (z - z_old if z > z_old else 1.0), 0.0), 1.0) * c.dt
        s.td_offset = math.hypot(s.x[0] - c.platform[0], s.x[1] - c.platform[1])
        s.td_speed = (z - z_old) / c.dt
        s.td_hspeed = ground_speed(s)
        tilt = max(abs(s.x[3]), abs(s.x[4]))
        verdict = DOCKED
        if s.td_offset > c.max_offset:
            verdict = MISSED
        elif s.td_speed > c.max_speed or s.td_hspeed > c.max_hspeed:
            verdict = HARD
        elif tilt > c.max_tilt:
            verdict = TILTED
        finish(c, s, verdict, s.td_t)
    elif s.phase == DOCKING and (
        (s.unseen > c.lost_timeout + 1e-9 and z_plat - z > c.blind_height)
        or (s.lost_frame and not c.dead_reckoning)
    ):
        finish(c, s, TARGET_LOST, t + c.dt)
    elif s.k + 1 >= c.n_steps:  # a step-1-only mission that held its position succeeded
        held = c.steps_mode == PREDOCK_ONLY and not math.isnan(s.positioned_t)
        finish(c, s, POSITIONED if held else TIMEOUT, t + c.dt)


@njit
def ground_speed(s) -> float:
    """The horizontal speed over ground, sqrt(xdot^2 + ydot^2) of R nu_r + v_c (secs. 1, 2)."""
    R = np.empty((3, 3))
    rot_zyx(s.x[3], s.x[4], s.x[5], R)
    v = np.zeros(2)
    for i in range(2):
        v[i] = s.v_c[i] + R[i, 0] * s.x[6] + R[i, 1] * s.x[7] + R[i, 2] * s.x[8]
    return math.hypot(v[0], v[1])


@njit
def finish(c, s, outcome: int, t: float) -> None:
    s.outcome, s.end_t, s.phase = outcome, t, DONE
