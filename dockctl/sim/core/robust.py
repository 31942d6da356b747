"""The robust variant of both steps' laws (docs/robust.md, R1-R14).

The paper's laws (core.predock, core.docking) with what they lack at sea: a surge demand below
the Munk stability speed (R1), command filters for alpha and alpha_dot instead of a backward
difference (R2), bounded 1/eps terms and yaw rate (R3), estimates projected onto physical
bounds and frozen while an actuator saturates (R4), a roll law with roll-angle feedback, a
bounded 1/h and a level final descent (R5), and a switch that waits for the vehicle to be
still, with a bounded wait (R6), a step-2 heading that crabs across the current onto the
target (R7) and a step-2 roll that steers the lateral offset (R8); the current the laws read
may come from the navigation filter (R9, core.hooks.current_for_laws); in a sea that moves, a
quicker hold and a step-2 heading that follows the current (R10); a descent that goes wrong
abandoned for another (R11); step 2 steering where the current takes it (R12), descending no
faster than the pitch holds (R13), and pushing its last centimetres through a deadband
(R14). c is the controller's parameters record, s its state and sig its signals
(core.builtin: both the record over its state).
"""

from __future__ import annotations

import math

import numpy as np

from dockctl.sim.core import docking, predock
from dockctl.sim.core.frames import wrap
from dockctl.sim.core.jit import njit
from dockctl.sim.core.layout import ABORT_LOST, ABORT_OFFSET, ABORT_TILT

COMMAND_ZETA = 1.0  # damping ratio of the command filters
INTEGRAL_AUTHORITY = 0.05  # the integral term's share of the surge demand, at most [m/s]
MAX_CRAB = 0.3  # heading off the current's to move across it near the target [rad]
CRAB_SPEED = 0.2  # the crab angle is computed as if the current were at least this [m/s]
TURN_DISTANCE = 0.2  # under a weak current, turn towards a target further than this [m]
PITCH_QUIET = 0.1  # R1: pitch at which the surge bound is back at surge_limit [rad]
PITCH_RATE_QUIET = 0.05  # and pitch rate [rad/s]
PITCH_RECOVERY = 0.2  # R1: pitch beyond which the surge bound falls further [rad]
LATERAL_DAMPING = 2.0  # R8: time constant of the lateral speed's term [s]
GATE_GAIN = 0.5  # R15: the hold at the gate, heave speed per metre off its height [1/s]
PUSH_GAIN = 10.0  # R14: heave force per metre of the integrated speed shortfall [N/m]
PUSH_AUTHORITY = 0.1  # and its share of the heave bound, at most


@njit
def command_filter(f: np.ndarray, alpha: float, c, fresh: bool) -> tuple[float, float]:
    """R2: (alpha_f, alpha_f_dot) of the second-order filter
    alpha_f_ddot = omega^2 (alpha - alpha_f) - 2 zeta omega alpha_f_dot, f = [alpha_f,
    alpha_f_dot] advanced by one step (semi-implicit Euler); starts at rest on alpha."""
    if fresh:
        f[0], f[1] = alpha, 0.0
    w = c.omega_f
    f[1] += c.dt * (w * w * (alpha - f[0]) - 2.0 * COMMAND_ZETA * w * f[1])
    f[0] += c.dt * f[1]
    return f[0], f[1]


@njit
def adapt(theta: np.ndarray, rate: np.ndarray, lo: np.ndarray, hi: np.ndarray, c, sig) -> None:
    """R4: theta += dt rate, projected onto [lo, hi]; frozen while an actuator saturates."""
    for i in range(4):
        if abs(sig.tau_cmd[i]) > c.tau_max[i]:
            return
    for i in range(theta.shape[0]):
        theta[i] = min(max(theta[i] + c.dt * rate[i], lo[i]), hi[i])


@njit
def surge_demand(c, s, sig) -> float:
    """R1 and R3: alpha_u from the signed error along the heading e_x = eps cos(gamma) (behind
    the target it is negative: the vehicle backs rather than turns round), a bounded integral
    of e_x near the target (it takes out what a biased current estimate leaves), the head
    current, all below the Munk speed."""
    e_x = sig.eps * math.cos(sig.gamma)
    xi_max = INTEGRAL_AUTHORITY / max(c.k_i, 1e-9)
    if sig.eps < c.eps_near:
        s.xi = min(max(s.xi + c.dt * e_x, -xi_max), xi_max)
    demand = c.k_x * e_x + c.k_i * s.xi - sig.V_hat * math.cos(sig.y[5] - sig.psi_w_hat)
    u_max = surge_bound(c, sig)
    return min(max(demand, -u_max), u_max)  # (the command filter smooths the corner)


@njit
def surge_bound(c, sig) -> float:
    """R1: u_max, raised towards u_quiet as long as pitch and pitch rate stay well inside
    what the restoring moment holds (near U_crit the pitch mode is slow, and a disturbance
    grows before it is damped): quiet = 1 - |theta| / PITCH_QUIET - |q| / PITCH_RATE_QUIET."""
    quiet = 1.0 - abs(sig.y[4]) / PITCH_QUIET - abs(sig.y[10]) / PITCH_RATE_QUIET
    u_max = c.u_max + (c.u_quiet - c.u_max) * min(max(quiet, 0.0), 1.0)
    return u_max * pitch_recovery(sig.y[4])


@njit
def pitch_recovery(theta: float) -> float:
    """R1: the share of the bound left once pitch runs away regardless (the relative surge
    speed is estimated, not measured: a current estimate off by 0.1 m/s puts u that much
    above the bound): 1 up to PITCH_RECOVERY, falling to a half at twice that."""
    excess = (abs(theta) - PITCH_RECOVERY) / PITCH_RECOVERY
    return 1.0 - 0.5 * min(max(excess, 0.0), 1.0)


@njit
def bearing_weight(c, eps: float) -> float:
    """R3: 1 far out, 0 within a third of near_distance: the bearing flips by pi as the
    vehicle passes over the target, and position noise must not steer the yaw there."""
    return min(max(1.5 * eps / c.eps_near - 0.5, 0.0), 1.0)


@njit
def yaw_rate_demand(c, s, sig) -> float:
    """R3: law (20)'s alpha_r far out (its 1/eps terms bounded), blended near the target into
    a hold: into the current, crabbing across it to take out the lateral error e_y; under a
    weak current, whose direction is noise, turning the target onto the fore-aft axis (ahead
    or astern) while it is further than position noise."""
    eps, gamma, V_hat, psi_w_hat = sig.eps, sig.gamma, sig.V_hat, sig.psi_w_hat
    psi, v = sig.y[5], sig.y[7]
    inv_eps, cg = 1.0 / max(eps, c.eps_floor), math.cos(gamma)
    far = (
        c.k_r * gamma
        + c.k_u * math.sin(gamma)
        - v * cg * inv_eps
        + V_hat * math.sin(psi - psi_w_hat) * cg * inv_eps
    )
    into_current = c.k_hold * wrap(psi_w_hat + math.pi + hold_crab(c, sig) - psi)
    onto_axis = c.k_hold * 0.5 * math.sin(2.0 * gamma) * min(eps / TURN_DISTANCE, 1.0)
    weight = min(V_hat / (c.min_current + 1e-9), 1.0)  # full where the switch tests heading
    hold = weight * into_current + (1.0 - weight) * onto_axis
    s.hold_f += c.dt / c.hold_time * (hold - s.hold_f)  # slower than position noise
    near = bearing_weight(c, eps)
    return min(max(near * far + (1.0 - near) * s.hold_f, -c.alpha_r_max), c.alpha_r_max)


@njit
def hold_crab(c, sig) -> float:
    """R3: the heading off the current's that carries the vehicle across it onto the target
    at about k_lat e_y."""
    e_y = sig.eps * math.sin(sig.gamma)
    return min(max(c.k_lat * e_y / max(sig.V_hat, CRAB_SPEED), -MAX_CRAB), MAX_CRAB)


@njit
def predock_law(c, s, sig) -> None:
    """Step 1: law (20) with R1 and R3, (25)/(28) with R2 and R4, the auxiliary loops."""
    y = sig.y
    u, v, w, p, r = y[6], y[7], y[8], y[9], y[11]
    a_u, a_u_dot = command_filter(s.alpha1_f[0], surge_demand(c, s, sig), c, s.fresh1)
    a_r, a_r_dot = command_filter(s.alpha1_f[1], yaw_rate_demand(c, s, sig), c, s.fresh1)
    s.fresh1 = False
    z_u, z_r = u - a_u, r - a_r
    eps = max(sig.eps, c.eps_floor)
    gamma = bearing_weight(c, sig.eps) * sig.gamma  # (25)'s cross terms fade with it (R3)
    tau_u, tau_r = predock.dynamic_law(
        s.theta, a_u_dot, a_r_dot, u, v, r, z_u, z_r, eps, gamma, c, sig.theta_dot
    )
    tau_w, tau_p = predock.auxiliary_loops(y[2], s.z_hold, w, y[3], p, c)
    sig.tau_cmd[0], sig.tau_cmd[1], sig.tau_cmd[2], sig.tau_cmd[3] = tau_u, tau_w, tau_p, tau_r
    adapt(s.theta, sig.theta_dot, c.theta_lo, c.theta_hi, c, sig)
    sig.alpha1[0], sig.alpha1[1] = a_u, a_r
    sig.z1[0], sig.z1[1] = z_u, z_r


@njit
def roll_rate_demand(c, s, sig, alpha_p: float) -> float:
    """R5: law (31)'s roll rate with roll-angle feedback: roll beyond phi_max is pushed back,
    and below level_height the vehicle levels out for a vertical final descent. With
    k_roll_lateral, R8's roll angle in place of (31)."""
    phi = sig.y[3]
    h = c.Z_r - s.e[2]
    if h < c.level_height:
        return -c.k_roll * phi
    if c.k_roll_lat > 0.0:
        return c.k_roll * (lateral_roll(c, s, sig) - phi)
    excess = phi - min(max(phi, -c.phi_max), c.phi_max)
    return alpha_p - c.k_roll * excess


@njit
def docking_law(c, s, sig) -> None:
    """Step 2: law (31) with R5 and a bounded 1/h, (38)/(39) with R2 and R4, yaw hold."""
    y = sig.y
    e = s.e
    u_w, v_w = sig.nu_c_hat[0], sig.nu_c_hat[1]
    h = max(c.Z_r - e[2], c.h_floor)
    e_y = lateral_offset(c, s, sig)
    a_u = min(max(-c.k_eu * e[0] - u_w, -c.u_quiet), c.u_quiet)  # R1 holds in step 2 too
    w_d = min(e[1] * y[9] - c.k_ew * (e[2] - c.Z_r) + c.w_0, munk_descent(c, y[6], a_u))
    if c.td_gate[0] > 0.0:
        w_d = touchdown_gate(c, s, sig, w_d, e_y, a_u)
    alpha = (a_u, roll_rate_demand(c, s, sig, (y[7] + v_w) / h + c.k_ev * e[1]), w_d)
    nu_of_alpha = (y[6], y[9], y[8])  # (u_r, p, w): what alpha_u2, alpha_p, alpha_w steer
    for i in range(3):
        a, a_dot = command_filter(s.alpha2_f[i], alpha[i], c, s.fresh2)
        sig.alpha2[i], sig.alpha2_dot[i] = a, a_dot
        sig.z2[i] = nu_of_alpha[i] - a
    s.fresh2 = False
    tau_u, tau_w, tau_p = docking.dynamic_law(
        s.theta_v, sig.alpha2_dot, e, y[6:], y[3], sig.z2, c, sig.theta_v_dot
    )
    tau_w += touchdown_push(c, s, sig)
    heading = s.psi_ref + current_turn(c, s, sig) + crab_angle(c, s, sig, e_y)
    tau_r = docking.yaw_hold(y[5], heading, y[11], c)
    sig.tau_cmd[0], sig.tau_cmd[1], sig.tau_cmd[2], sig.tau_cmd[3] = tau_u, tau_w, tau_p, tau_r
    adapt(s.theta_v, sig.theta_v_dot, c.theta_v_lo, c.theta_v_hi, c, sig)


@njit
def touchdown_gate(c, s, sig, w_d: float, e_y: float, a_u: float) -> float:
    """R15: the heave demand at the gate: the law's above it; at it, a hold until the target
    is within the offset and the ground speed's mean square over the averaging time is
    below the speed's square (a lull of the waves); then the landing at its own speed, no
    faster than keeps the Munk moment within the gate's pitch (R13's bound, u w <= uw_max)."""
    height, offset, speed, averaging, descent, uw_max = c.td_gate
    descent = min(descent, uw_max / max(abs(sig.y[6]), abs(a_u), 1e-3))
    if s.fresh2:
        s.gate_open, s.gate_ms = 0.0, 0.0
    v_x, v_y = sig.y[6] + sig.nu_c_hat[0], lateral_speed(sig)
    s.gate_ms += c.dt / averaging * (v_x * v_x + v_y * v_y - s.gate_ms)
    h = c.Z_r - s.e[2]
    if s.gate_open or h > height:
        return descent if s.gate_open else w_d
    if math.hypot(s.e[0], e_y) < offset and s.gate_ms < speed * speed:
        s.gate_open = 1.0
        return descent
    return GATE_GAIN * (h - height)  # hold at the gate's height


@njit
def touchdown_push(c, s, sig) -> float:
    """R14: below level_height, the integral of the heave speed's shortfall from its demand,
    so that a demand a deadband or a weak thruster swallows grows until the vehicle moves
    (the law's own terms hold still at w = 0 and a constant demand); it only adds, and at
    most PUSH_AUTHORITY of the heave bound."""
    if c.Z_r - s.e[2] >= c.level_height:
        s.xi_w = 0.0
        return 0.0
    xi_max = PUSH_AUTHORITY * c.tau_max[1] / PUSH_GAIN
    s.xi_w = min(max(s.xi_w + c.dt * (sig.alpha2[2] - sig.y[8]), 0.0), xi_max)
    return PUSH_GAIN * s.xi_w


@njit
def munk_descent(c, u: float, alpha_u: float) -> float:
    """R13: the descent speed whose Munk moment (m_w - m_u) u w the restoring moment z_g W
    sin(theta) holds at descent_pitch: u w <= U_crit^2 sin(descent_pitch) (inf: no bound),
    for u the surge speed or its demand, whichever is faster (at the switch the surge
    builds up while the descent does)."""
    return c.munk_uw / max(abs(u), abs(alpha_u), 1e-3)


@njit
def lateral_roll(c, s, sig) -> float:
    """R8: phi_d, the roll that tilts the heave thrust of the descent towards the target."""
    demand = c.k_roll_lat * (lateral_offset(c, s, sig) - LATERAL_DAMPING * lateral_speed(sig))
    return -min(max(demand, -c.phi_max), c.phi_max)


@njit
def lateral_speed(sig) -> float:
    """v_s, the vehicle's starboard speed over ground in the level frame (R8)."""
    phi = sig.y[3]
    return (sig.y[7] + sig.nu_c_hat[1]) * math.cos(phi) - sig.y[8] * math.sin(phi)


@njit
def lateral_offset(c, s, sig) -> float:
    """e_y, the target's offset across the heading in the level frame (starboard positive),
    from the visual error e = P_r - P with P = (-e_u, -e_v, h) rotated back through the roll
    (the camera rolls with the vehicle: e_v alone mixes offset and roll)."""
    phi = sig.y[3]
    return -(s.e[1] * math.cos(phi) + (c.Z_r - s.e[2]) * math.sin(phi))


@njit
def crab_angle(c, s, sig, e_y: float) -> float:
    """R7: the heading offset from psi_ref that lets the current carry the vehicle across
    onto the target: the roll law turns the camera onto the target but moves the vehicle
    little, while a heading off the current by delta drifts it sideways at about V delta."""
    e_ahead = e_y - c.k_crab[1] * lateral_speed(sig)  # R12: the offset it is drifting to
    crab = min(max(c.k_crab[0] * e_ahead / max(sig.V_hat, CRAB_SPEED), -MAX_CRAB), MAX_CRAB)
    s.crab_f += c.dt / c.hold_time * (crab - s.crab_f)
    return s.crab_f


@njit
def current_turn(c, s, sig) -> float:
    """R10: how far the estimated current has turned since the switch, low-passed: step 2's
    heading follows it, or a current that wanders drifts the vehicle across at V times
    the angle (psi_ref itself stays: it is the heading of the reference image)."""
    if not c.track_current or sig.V_hat < c.min_current:
        return s.track_f
    turn = wrap(sig.psi_w_hat + math.pi - s.psi_ref)
    s.track_f += c.dt / c.hold_time * (turn - s.track_f)
    return s.track_f


@njit
def abort_reason(c, s, sig) -> int:
    """R11: the target lost for longer than lost_timeout above the blind height, or, below
    abort_height, the estimated horizontal offset or tilt past its limit; by the vehicle's
    own estimates (its depth, its visual error, its attitude), never the truth."""
    h = c.platform[2] - sig.y[2]
    if s.unseen > c.lost_timeout + 1e-9 and h > c.blind_height:
        return ABORT_LOST
    if h >= c.abort_height:
        return 0
    theta = sig.y[4]
    e_x = s.e[0] * math.cos(theta) - (c.Z_r - s.e[2]) * math.sin(theta)
    if math.hypot(e_x, lateral_offset(c, s, sig)) > c.abort_offset:
        return ABORT_OFFSET
    if max(abs(sig.y[3]), abs(theta)) > c.abort_tilt:
        return ABORT_TILT
    return 0


@njit
def still(c, s, sig) -> bool:
    """R6: the vehicle has stopped turning and drifting sideways (a switch made while still
    turning lands tilted), close above the target (an offset left at the switch is what
    the descent has to take out). Once sec. 7's condition has held for switch_wait in all
    (under a weak current the vehicle can hover near the target for minutes without
    meeting it), the thresholds are doubled: a bounded wait, then step 2's visual servo
    takes out what is left; after twice switch_wait, the fallback: sec. 7's condition alone.
    The navigation filter's position standard deviation must be within the distance
    threshold too (a filter that has lost its fixes is not close above anything)."""
    if s.waited > 2.0 * c.switch_wait:
        return True  # the fallback: sec. 7's condition alone
    relax = 2.0 if s.waited > c.switch_wait else 1.0
    lateral = sig.y[7] + sig.nu_c_hat[1]  # sway over ground: v_r plus the current's
    sigma = math.sqrt(s.nav_P[0, 0] + s.nav_P[1, 1])  # 0 outside the filtered mode
    return (
        abs(sig.y[11]) < relax * c.switch_r_max
        and abs(lateral) < relax * c.switch_v_max
        and sig.eps < relax * c.switch_eps_max
        and sigma < relax * c.switch_eps_max
    )
