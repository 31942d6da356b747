"""The built-in controllers, the paper's laws (model.md secs. 4, 5) and the robust variant
(docs/robust.md), as plugins of the interface every controller uses (core.hooks,
docs/controllers.md): cfuncs of LAW and RULE that read nothing but what a plugin is given.

Their parameters are the case's constants that their laws read
(builtin_layout.BUILTIN_PARAMS, packed from the case's record by sim.pack), their state the
laws' own states and signals (builtin_layout.BUILTIN_STATE): each is a record over its
array, under the names the laws use, so that the same functions give the same bits as when
they were compiled into the loop. The loop keeps their estimates and their alpha and z as its
channels (CHANNELS).
"""

from __future__ import annotations

import math

from numba import carray, cfunc, types
from numba.extending import intrinsic

from dockctl.sim.core import docking, predock, robust
from dockctl.sim.core.builtin_layout import BUILTIN_PARAMS, BUILTIN_STATE
from dockctl.sim.core.hooks import (
    EPS,
    FIRST,
    LAW,
    NO_HOOKS,
    NU_C,
    PSI_REF,
    RULE,
    TARGET,
    UNSEEN,
    V_W,
    VAR,
    WAITED,
    E,
    Hooks,
    Y,
)
from dockctl.sim.core.jit import njit
from dockctl.sim.core.layout import CHANNELS_KEPT, N_OBS

_STATE_OF = ("theta", "theta_v", "alpha1", "z1", "alpha2", "z2")  # CHANNELS_KEPT's fields
CHANNELS = {
    k: BUILTIN_STATE.fields[f][1] // 8 for k, f in zip(CHANNELS_KEPT, _STATE_OF, strict=True)
}
STATE_SIZE = BUILTIN_STATE.itemsize // 8


@intrinsic
def _void(typingctx, ptr):
    """A float64 pointer as void*, for carray to view it as a record."""

    def codegen(context, builder, sig, args):
        return builder.bitcast(args[0], context.get_value_type(types.voidptr))

    return types.voidptr(ptr), codegen


@njit
def _records(obs, params, state):
    """(o, cs, xs): the observations, and the parameters and the state as one-record arrays
    (a record cannot be returned) with what the laws read of this step's observations."""
    o = carray(obs, N_OBS)
    cs = carray(_void(params), 1, dtype=BUILTIN_PARAMS)
    xs = carray(_void(state), 1, dtype=BUILTIN_STATE)
    _given(o, cs[0], xs[0])
    return o, cs, xs


@njit
def _given(o, c, x) -> None:
    if x.started == 0.0:  # a case's first call: the estimates' initial values (sec. 7)
        x.theta[:] = c.theta0
        x.theta_v[:] = c.theta_v0
        x.started = 1.0
    for i in range(12):
        x.y[i] = o[Y + i]
    x.eps, x.gamma = o[EPS], o[EPS + 1]
    x.V_hat, x.psi_w_hat = o[V_W], o[V_W + 1]
    for i in range(3):
        x.nu_c_hat[i], x.e[i] = o[NU_C + i], o[E + i]
    x.unseen, x.psi_ref, x.waited = o[UNSEEN], o[PSI_REF], o[WAITED]
    x.nav_P[0, 0], x.nav_P[1, 1] = o[VAR], o[VAR + 1]
    x.z_hold = o[TARGET + 2]


@njit
def _demand(x, tau) -> int:
    t = carray(tau, 4)
    for i in range(4):
        t[i] = x.tau_cmd[i]
    return 0


@njit
def _descent(o, c, x) -> None:
    """A descent's first step: its estimates start again from theta^_v(0) (sec. 7)."""
    x.fresh2 = o[FIRST]
    if x.fresh2:
        x.theta_v[:] = c.theta_v0


# --- the paper's laws ------------------------------------------------------------------------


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
    tau_w, tau_p = predock.auxiliary_loops(y[2], s.z_hold, w, y[3], p, c)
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


@njit
def _step1(obs, params, state, tau, robust_laws: bool) -> int:
    """Step 1's law (the paper's, or the robust variant's) over the records of the arrays;
    its demand into tau."""
    o, cs, xs = _records(obs, params, state)
    c, x = cs[0], xs[0]
    x.fresh1 = o[FIRST]
    if x.fresh1:  # R11: a descent abandoned leaves no heading offsets to the next
        x.crab_f = x.track_f = 0.0
    if robust_laws:
        robust.predock_law(c, x, x)
    else:
        paper_predock(c, x, x)
    return _demand(x, tau)


@njit
def _step2(obs, params, state, tau, robust_laws: bool) -> int:
    """Step 2's law, likewise, its estimates from theta^_v(0) at each descent's start."""
    o, cs, xs = _records(obs, params, state)
    c, x = cs[0], xs[0]
    _descent(o, c, x)
    if robust_laws:
        robust.docking_law(c, x, x)
    else:
        paper_docking(c, x, x)
    return _demand(x, tau)


@cfunc(LAW, cache=True)
def paper_step1(obs, params, nominal, state, tau):
    return _step1(obs, params, state, tau, False)


@cfunc(LAW, cache=True)
def paper_step2(obs, params, nominal, state, tau):
    return _step2(obs, params, state, tau, False)


# --- the robust variant ----------------------------------------------------------------------


@cfunc(LAW, cache=True)
def robust_step1(obs, params, nominal, state, tau):
    return _step1(obs, params, state, tau, True)


@cfunc(LAW, cache=True)
def robust_step2(obs, params, nominal, state, tau):
    return _step2(obs, params, state, tau, True)


@cfunc(RULE, cache=True)
def robust_switch(obs, params, nominal, state):
    """R6: switch once still; step 2 then holds the heading into the estimated current."""
    o, cs, xs = _records(obs, params, state)
    c, x = cs[0], xs[0]
    if x.V_hat >= c.min_current:
        o[PSI_REF] = x.psi_w_hat + math.pi
    return 1 if robust.still(c, x, x) else 0


@cfunc(RULE, cache=True)
def robust_abort(obs, params, nominal, state):
    """R11's reasons, as the interface codes them (core.hooks.ABORT_CODES)."""
    o, cs, xs = _records(obs, params, state)
    c, x = cs[0], xs[0]
    reason = robust.abort_reason(c, x, x)
    return reason + 1 if reason else 0


PAPER = Hooks(paper_step1, paper_step2, NO_HOOKS[2], NO_HOOKS[3])
ROBUST = Hooks(robust_step1, robust_step2, robust_switch, robust_abort)
