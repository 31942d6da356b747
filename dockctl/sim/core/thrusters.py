"""Actuation (model.md sec. 2.2): the commanded generalised force clipped at its bounds, or
allocated to the thrusters by the pseudo-inverse of the allocation matrix, rotation first,
each thruster limited, deadbanded and lagged, and the force they deliver; with R17's held
sway and pitch beside it (docs/robust.md). c is the case's constants record, s its state,
sig this step's signals.
"""

from __future__ import annotations

import math

import numpy as np

from dockctl.sim.core import robust
from dockctl.sim.core.jit import njit
from dockctl.sim.core.layout import DOCKING
from dockctl.sim.core.vehicle import (
    ACTUATED_DOF,  # the rows of the generalised force the laws command
)

TOL = 1e-9  # relative: a demand the allocation meets to this is not saturated


@njit
def _headroom(c, base: np.ndarray, d: np.ndarray) -> float:
    """The largest k in [0, 1] with every thrust base + k d within its limits."""
    k = 1.0
    for j in range(c.n_thr):
        if d[j] > 0.0:
            k = min(k, (c.thr_fwd[j] - base[j]) / d[j])
        elif d[j] < 0.0:
            k = min(k, (-c.thr_rev[j] - base[j]) / d[j])
    return max(k, 0.0)


@njit
def efficiency(c, s, j: int) -> float:
    """Thruster j's share of its thrust delivered: its own, or a fault's while it holds
    (faults.thruster)."""
    t = s.k * c.dt
    if j == c.fault_thr and c.fault_window[0] <= t < c.fault_window[1]:
        return c.fault_eff
    return c.thr_eff[j]


@njit
def supplied(c, thrust: float) -> float:
    """The thrust delivered at the supply voltage, for thrust allocated at the rated one
    (the curve's limits scale direction by direction; 1 and 1 without a curve)."""
    return thrust * (c.thr_supply[0] if thrust >= 0.0 else c.thr_supply[1])


@njit
def allocate(c, s, sig, tau6: np.ndarray) -> None:
    """Thrusts for sig.tau_cmd (surge, heave, roll, yaw): the rotational axes first (roll
    keeps the camera on the target and a tilted touchdown fails; yaw holds the heading into
    the current), then surge and heave scaled into what headroom is left; deadband, then the
    first-order lag exp(-dt / T); the delivered force into tau6 (6,) and sig.tau, an axis
    flagged saturated where its demand was not met, and a thruster counted saturated in
    s.thr_sat_steps where its share of the unlimited allocation is beyond its limit."""
    n = c.n_thr
    hi, lo, zero, f = sig.thr_work[0], sig.thr_work[1], sig.thr_work[2], sig.thr_work[3]
    for j in range(n):
        hi[j] = c.thr_pinv[j, 2] * sig.tau_cmd[2] + c.thr_pinv[j, 3] * sig.tau_cmd[3]
        for i in range(2):  # R17's sway and pitch come first, with the rotation
            if sig.tau_held[i] != 0.0:
                hi[j] += c.thr_pinv_held[j, i] * sig.tau_held[i]
        lo[j] = c.thr_pinv[j, 0] * sig.tau_cmd[0] + c.thr_pinv[j, 1] * sig.tau_cmd[1]
        zero[j] = 0.0
    for j in range(n):  # each thruster's share of the demand, before any limit
        wanted = hi[j] + lo[j]
        s.thr_peak[j] = max(s.thr_peak[j], abs(wanted))
        if wanted > c.thr_fwd[j] * (1.0 + TOL) or wanted < -c.thr_rev[j] * (1.0 + TOL):
            s.thr_sat_steps[j] += 1.0
    k_hi = _headroom(c, zero, hi)
    for j in range(n):
        f[j] = hi[j] * k_hi
    k_lo = _headroom(c, f, lo)
    for j in range(n):
        f[j] = f[j] + lo[j] * k_lo
    a = math.exp(-c.dt / c.thr_tau) if c.thr_tau > 0.0 else 0.0
    for j in range(n):
        cmd = 0.0 if abs(f[j]) < c.thr_deadband[j] else f[j]
        s.thrust[j] = a * s.thrust[j] + (1.0 - a) * cmd
    for i in range(6):
        tau6[i] = 0.0
        for j in range(n):
            tau6[i] += c.thr_B[i, j] * efficiency(c, s, j) * supplied(c, s.thrust[j])
    for i in range(4):
        met = 0.0  # what the limited allocation asks of this axis, before lag and deadband
        for j in range(n):
            met += c.thr_B[ACTUATED_DOF[i], j] * f[j]
        demand = sig.tau_cmd[i]
        sig.tau[i] = tau6[ACTUATED_DOF[i]]
        sig.tau_nav[i] = 0.0  # what the vehicle's own thruster model expects: no efficiency
        for j in range(n):
            sig.tau_nav[i] += c.thr_B[ACTUATED_DOF[i], j] * s.thrust[j]
        sig.saturated[i] = 1.0 if abs(met - demand) > TOL * (1.0 + abs(demand)) else 0.0


@njit
def actuate(c, s, sig) -> None:
    """Saturation (sec. 2): the plant gets the bounded command, or what the thrusters
    deliver of it (sec. 2.2, allocate), with R17's held sway and pitch beside it."""
    held_axes(c, s, sig)
    if c.thr_on:
        allocate(c, s, sig, sig.rk4[5])
        return
    for i in range(4):
        b, cmd = c.tau_max[i], sig.tau_cmd[i]
        sig.tau[i] = sig.tau_nav[i] = min(max(cmd, -b), b)
        sig.saturated[i] = 1.0 if abs(cmd) > b else 0.0


SWAY_SPEED = 0.1  # R17: step 2's sway demand onto the target at most [m/s]


@njit
def held_axes(c, s, sig) -> None:
    """R17 (docs/robust.md): what the laws leave free, held where the vehicle's thrusters
    reach it: sway steered onto the target across the heading, tau_v = -k_v (v_s - k e_y)
    (or damped against the water, -k_v v_r), and pitch held, tau_q = -k theta - k_q q, of the
    measured state; the ideal propulsion clips each at its bound."""
    tau_v = 0.0
    if c.k_sway != 0.0:
        if c.k_sway_offset != 0.0:
            if s.phase == DOCKING:
                e_y = robust.lateral_offset(c, s, sig)
            else:
                e_y = sig.eps * math.sin(sig.gamma)
            v_d = min(max(c.k_sway_offset * e_y, -SWAY_SPEED), SWAY_SPEED)
            tau_v = -c.k_sway * (robust.lateral_speed(sig) - v_d)
        else:
            tau_v = -c.k_sway * sig.y[7]
    k, k_q = c.k_pitch[0], c.k_pitch[1]
    tau_q = -k * sig.y[4] - k_q * sig.y[10] if k != 0.0 or k_q != 0.0 else 0.0
    sig.tau_held[0], sig.tau_held[1] = tau_v, tau_q
    if not c.thr_on:
        for i in range(2):
            b = c.tau_held_max[i]
            sig.tau_held[i] = min(max(sig.tau_held[i], -b), b)
