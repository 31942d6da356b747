"""The laws, written once as plain functions of the hook arrays (obs, params p, nominal n,
own state x; a law writes tau), compiled here into numba cfuncs (HOOKS) and run as they are
by the plain-Python twin (twin.LosPid): the same arithmetic, the same numbers. Each function
is register_jitable: plain Python when Python calls it, compiled inline when numba does.

State: x[0] the surge loop's integral [m], x[1] unused.
"""

from __future__ import annotations

import math

from numba import cfunc, njit
from numba.extending import register_jitable

from dockctl.controller import LAW, RULE, Hooks, index, rule_views, views

# observations and nominal values by name (dockctl.controller.OBS, NOMINAL)
T, DT, FIRST = index("t"), index("dt"), index("first")
X, Y, Z, PHI, PSI = index("x"), index("y"), index("z"), index("phi"), index("psi")
U, V, W, P, R = index("u"), index("v"), index("w"), index("p"), index("r")
X_DP, Y_DP, Z_DP, Z_PF = index("x_dp"), index("y_dp"), index("z_dp"), index("z_platform")
V_WX, V_WY, EPS, GAMMA = index("v_wx"), index("v_wy"), index("eps"), index("gamma")
E_U, E_V, E_W, PSI_REF = index("e_u"), index("e_v"), index("e_w"), index("psi_ref")
M11, M33, M44, M66 = index("m_11"), index("m_33"), index("m_44"), index("m_66")
D1, D3, D4, D6, ZGW = index("d_1"), index("d_3"), index("d_4"), index("d_6"), index("zg_W")
# parameters, in Params' order
(U_MAX, K_X, HOLD, K_LAT, K_PSI, R_MAX, K_U, K_IU, K_R, K_Z, K_W, K_PHI, K_P) = range(13)
(K_EU, K_EV, K_EW, W_0, SWITCH_R, ABORT_OFF) = range(13, 19)


@register_jitable
def clip(v, lo, hi):
    return lo if v < lo else hi if v > hi else v


@register_jitable
def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


@register_jitable
def current_in_body(o):
    """(u_w, v_w): the estimated current along and across the heading [m/s]."""
    c, s = math.cos(o[PSI]), math.sin(o[PSI])
    return c * o[V_WX] + s * o[V_WY], -s * o[V_WX] + c * o[V_WY]


@register_jitable
def yaw_and_roll(o, p, n, psi_d, tau):
    """Heading loop to psi_d, roll to level (tau_r, tau_p)."""
    r_d = clip(p[K_PSI] * wrap(psi_d - o[PSI]), -p[R_MAX], p[R_MAX])
    tau[3] = n[M66] * p[K_R] * (r_d - o[R]) + n[D6] * r_d
    tau[2] = -n[M44] * (p[K_PHI] * o[PHI] + p[K_P] * o[P])


@register_jitable
def step1(o, p, n, x, tau):
    """Return and hold: line of sight to the DP point, then into the current near it."""
    u_w, v_w = current_in_body(o)
    if o[EPS] > p[HOLD] or math.hypot(o[V_WX], o[V_WY]) < 0.02:
        psi_d = math.atan2(o[Y_DP] - o[Y], o[X_DP] - o[X])
    else:  # face the current; steer its lateral error out by a small crab angle
        lateral = o[EPS] * math.sin(o[GAMMA])
        psi_d = math.atan2(-o[V_WY], -o[V_WX]) + clip(p[K_LAT] * lateral, -0.3, 0.3)
    along = o[EPS] * math.cos(o[GAMMA])
    u_d = clip(p[K_X] * along - u_w, -p[U_MAX], p[U_MAX])
    if o[FIRST] > 0.5:
        x[0] = 0.0
    x[0] = clip(x[0] + o[DT] * (u_d - o[U]), -2.0, 2.0)
    tau[0] = n[M11] * (p[K_U] * (u_d - o[U]) + p[K_IU] * x[0]) + n[D1] * u_d
    w_d = clip(p[K_Z] * (o[Z_DP] - o[Z]), -0.3, 0.3)
    tau[1] = n[M33] * p[K_W] * (w_d - o[W]) + n[D3] * w_d
    yaw_and_roll(o, p, n, psi_d, tau)


@register_jitable
def step2(o, p, n, x, tau):
    """Land: surge the platform under the camera, roll it onto the optical axis, descend
    with the height, hold the heading of the switch."""
    u_w, v_w = current_in_body(o)
    h = max(o[Z_PF] - o[Z_DP] - o[E_W], 0.05)
    u_d = clip(-p[K_EU] * o[E_U] - u_w, -p[U_MAX], p[U_MAX])
    tau[0] = n[M11] * p[K_U] * (u_d - o[U]) + n[D1] * u_d
    w_d = p[K_EW] * h + p[W_0]
    tau[1] = n[M33] * p[K_W] * (w_d - o[W]) + n[D3] * w_d
    # roll the platform onto the optical axis; near it the 1/h term would take over, and
    # roll itself is held within reach of level
    p_d = clip((o[V] + v_w) / max(h, 0.5) + p[K_EV] * o[E_V], -0.1, 0.1) - 0.5 * o[PHI]
    tau[2] = n[M44] * p[K_P] * (p_d - o[P]) + n[D4] * p_d + n[ZGW] * math.sin(o[PHI])
    r_d = clip(p[K_PSI] * wrap(o[PSI_REF] - o[PSI]), -p[R_MAX], p[R_MAX])
    tau[3] = n[M66] * p[K_R] * (r_d - o[R]) + n[D6] * r_d


@register_jitable
def switch(o, p, n, x):
    """Ready for step 2 once the heading has settled (beside dockctl's own condition)."""
    return 1 if abs(o[R]) < p[SWITCH_R] else 0


@register_jitable
def abort(o, p, n, x):
    """Abandon a descent that drifted abort_offset_m off the platform (0: never)."""
    off = math.hypot(o[E_U], o[E_V])
    return 1 if p[ABORT_OFF] > 0 and off > p[ABORT_OFF] else 0


_step1, _step2, _switch, _abort = njit(step1), njit(step2), njit(switch), njit(abort)


@cfunc(LAW, cache=True)
def step1_hook(obs, params, nominal, state, tau):
    o, p, n, x, t = views(obs, params, nominal, state, tau)
    _step1(o, p, n, x, t)
    return 0


@cfunc(LAW, cache=True)
def step2_hook(obs, params, nominal, state, tau):
    o, p, n, x, t = views(obs, params, nominal, state, tau)
    _step2(o, p, n, x, t)
    return 0


@cfunc(RULE, cache=True)
def switch_hook(obs, params, nominal, state):
    o, p, n, x = rule_views(obs, params, nominal, state)
    return _switch(o, p, n, x)


@cfunc(RULE, cache=True)
def abort_hook(obs, params, nominal, state):
    o, p, n, x = rule_views(obs, params, nominal, state)
    return _abort(o, p, n, x)


HOOKS = Hooks(step1_hook, step2_hook, switch_hook, abort_hook)
