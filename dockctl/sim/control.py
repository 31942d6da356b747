"""The controllers of each step, reached by variant (model.md secs. 4, 5).

`layout.VARIANTS` names the built-in variants; `control` runs the chosen one's law for the
case's current step, or a plugin's hooks h (sim.hooks: a controller of its own package,
which the loop is not compiled anew for). Each law writes the commanded thrust into sig.tau_cmd and
advances its own states (alpha of the previous step, parameter estimates) by forward Euler.
"""

from __future__ import annotations

import math

from dockctl.sim import docking, predock, robust
from dockctl.sim.hooks import ABORT, SWITCH, plugin_law, plugin_rule
from dockctl.sim.jit import njit
from dockctl.sim.layout import ABORT_PLUGIN, DOCKING, PAPER, PLUGIN, PREDOCK, ROBUST


@njit
def control(c, s, sig, h) -> None:
    """The control law of the case's step, or zero thrust once it is done."""
    sig.tau_cmd[:] = 0.0
    sig.alpha1[:] = 0.0
    sig.z1[:] = 0.0
    sig.alpha2[:] = 0.0
    sig.z2[:] = 0.0
    if c.variant == PAPER:
        if s.phase == PREDOCK:
            paper_predock(c, s, sig)
        elif s.phase == DOCKING:
            paper_docking(c, s, sig)
    elif c.variant == ROBUST:
        if s.phase == PREDOCK:
            robust.predock_law(c, s, sig)
        elif s.phase == DOCKING:
            robust.docking_law(c, s, sig)
    elif c.variant == PLUGIN:  # h: the plugin's hooks (sim.hooks), step 1's law first
        if s.phase == PREDOCK:
            plugin_law(c, s, sig, h[0])
        elif s.phase == DOCKING:
            plugin_law(c, s, sig, h[1])


@njit
def switch_heading(c, sig) -> float:
    """psi_ref, the heading step 2 holds: the heading at the switch (sec. 7), or for the
    robust variant the heading into the estimated current (R6)."""
    if c.variant == ROBUST and sig.V_hat >= c.min_current:
        return sig.psi_w_hat + math.pi
    return sig.y[5]


@njit
def current_for_laws(c, s) -> tuple[float, float]:
    """(v_wx, v_wy), the NED current the laws are given: observer (19)'s, or for the robust
    variant with current_estimate: filter the navigation filter's (R9)."""
    if c.variant == ROBUST and c.current_from_filter:
        return s.nav_X[6], s.nav_X[7]
    return s.v_wx, s.v_wy


@njit
def ready_to_switch(c, s, sig, h) -> bool:
    """The variant's own condition for the switch to step 2, beside sec. 7's."""
    if c.variant == PLUGIN:
        return plugin_rule(c, s, sig, h[2], SWITCH) == 1
    return robust.still(c, s, sig) if c.variant == ROBUST else True


@njit
def abort_reason(c, s, sig, h) -> int:
    """Why the variant abandons this descent (layout.ABORT_*), or 0: the robust variant's
    rule (R11), a plugin's abort rule; the paper's laws never do."""
    if c.variant == PLUGIN:
        return ABORT_PLUGIN if plugin_rule(c, s, sig, h[3], ABORT) == 1 else 0
    return robust.abort_reason(c, s, sig) if c.variant == ROBUST else 0


@njit
def paper_predock(c, s, sig) -> None:
    """Step 1: kinematic law (20), adaptive dynamic law (25)/(28), auxiliary loops.

    alpha_dot is the backward difference of alpha over one step, 0 at the phase's first step.
    """
    y = sig.y
    psi, u, v, w, p, r = y[5], y[6], y[7], y[8], y[9], y[11]
    a_u, a_r = predock.kinematic_law(sig.eps, sig.gamma, psi, v, sig.V_hat, sig.psi_w_hat, c)
    if s.fresh1:
        s.alpha1_prev[0], s.alpha1_prev[1] = a_u, a_r
        s.fresh1 = False
    a_u_dot = (a_u - s.alpha1_prev[0]) / c.dt
    a_r_dot = (a_r - s.alpha1_prev[1]) / c.dt
    z_u, z_r = u - a_u, r - a_r
    tau_u, tau_r = predock.dynamic_law(
        s.theta, a_u_dot, a_r_dot, u, v, r, z_u, z_r, sig.eps, sig.gamma, c, sig.theta_dot
    )
    tau_w, tau_p = predock.auxiliary_loops(y[2], w, y[3], p, c)
    sig.tau_cmd[0], sig.tau_cmd[1], sig.tau_cmd[2], sig.tau_cmd[3] = tau_u, tau_w, tau_p, tau_r
    s.alpha1_prev[0], s.alpha1_prev[1] = a_u, a_r
    for i in range(6):
        s.theta[i] += c.dt * sig.theta_dot[i]
    sig.alpha1[0], sig.alpha1[1] = a_u, a_r
    sig.z1[0], sig.z1[1] = z_u, z_r


@njit
def paper_docking(c, s, sig) -> None:
    """Step 2: kinematic law (31), adaptive dynamic law (38)/(39), yaw hold."""
    y = sig.y
    a = docking.kinematic_law(s.e, y[7], y[9], sig.nu_c_hat[0], sig.nu_c_hat[1], c)
    if s.fresh2:
        for i in range(3):
            s.alpha2_prev[i] = a[i]
        s.fresh2 = False
    nu_of_alpha = (y[6], y[9], y[8])  # (u_r, p, w): what alpha_u2, alpha_p, alpha_w steer
    for i in range(3):
        sig.alpha2_dot[i] = (a[i] - s.alpha2_prev[i]) / c.dt
        sig.alpha2[i] = a[i]
        sig.z2[i] = nu_of_alpha[i] - a[i]
    tau_u, tau_w, tau_p = docking.dynamic_law(
        s.theta_v, sig.alpha2_dot, s.e, y[6:], y[3], sig.z2, c, sig.theta_v_dot
    )
    tau_r = docking.yaw_hold(y[5], s.psi_ref, y[11], c)
    sig.tau_cmd[0], sig.tau_cmd[1], sig.tau_cmd[2], sig.tau_cmd[3] = tau_u, tau_w, tau_p, tau_r
    for i in range(3):
        s.alpha2_prev[i] = a[i]
    for i in range(8):
        s.theta_v[i] += c.dt * sig.theta_v_dot[i]
