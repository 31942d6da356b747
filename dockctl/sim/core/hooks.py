"""The controller interface inside the core (docs/controllers.md): what a controller plugin
is given each step, what it returns, and the core's calls of its hooks.

A plugin's hooks are C-callable functions (numba cfuncs of the signatures LAW and RULE, or a
plain-Python controller's methods behind ctypes callbacks), passed into the compiled loop as
their addresses (an int64 array: typed as fast as any array at each call) and called there
as first-class functions: the loop is compiled once for any plugin, and a hook receives four
arrays, never the case's records, so that it cannot reach the truth:

- obs (N_OBS): this step's observations, by the indices of OBS: time, phase, the navigation
  estimate (model.md sec. 3), the target, the estimated current, the visual measurement
  (sec. 6) and the heading step 2 holds;
- params (MAX_PARAMS): the controller's parameters, its pydantic model's fields in order;
- nominal (N_NOMINAL): the nominal vehicle (NOMINAL), what any controller may know of it;
- state (MAX_STATE): the controller's own state, zero at the start of a case, kept between
  steps and phases.

A law writes the generalised demand (tau_u [N], tau_w [N], tau_p [N m], tau_r [N m]) into
tau and returns 0; a rule returns 0 or 1, an abort rule also its reason (ABORT_CODES), and a
switch rule may set the heading step 2 holds (obs psi_ref); any other return is the plugin's
error code, which ends the case as an error. The channels a plugin declares it keeps in its
state (its estimates, its alpha and z) are the loop's after each law. The built-in two are
plugins like any other (core.builtin).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import carray, cfunc, types
from numba.core import cgutils
from numba.core.errors import NumbaExperimentalFeatureWarning
from numba.extending import intrinsic

from dockctl.sim.core.jit import njit
from dockctl.sim.core.layout import (
    ABORT_LOST,
    ABORT_OFFSET,
    ABORT_PLUGIN,
    ABORT_TILT,
    DOCKING,
    DONE,
    MAX_PARAMS,
    MAX_STATE,
    N_NOMINAL,
    N_OBS,
    PLUGIN,
)

# first-class functions are what lets the loop call any plugin without being compiled anew
warnings.filterwarnings("ignore", category=NumbaExperimentalFeatureWarning)
F8P = types.CPointer(types.float64)
LAW = types.int64(F8P, F8P, F8P, F8P, F8P)  # (obs, params, nominal, state, tau) -> status
RULE = types.int64(F8P, F8P, F8P, F8P)  # (obs, params, nominal, state) -> 0, 1 or < 0
# the rendered camera's hook, the fifth address where a case has one (core.camera.rendered)
CAMERA = types.int64(F8P, F8P)  # (pose, found) -> markers found, or < 0

# obs: name, unit, meaning (the order is the array's)
OBS = (
    ("t", "s", "time since the mission's start"),
    ("dt", "s", "control step"),
    ("phase", "", "1 in step 1 (return and hold), 2 in step 2 (landing)"),
    ("first", "", "1 at the first step of this phase (of this descent), else 0"),
    ("x", "m", "estimated north position"),
    ("y", "m", "estimated east position"),
    ("z", "m", "estimated depth"),
    ("phi", "rad", "estimated roll"),
    ("theta", "rad", "estimated pitch"),
    ("psi", "rad", "estimated heading"),
    ("u", "m/s", "estimated surge speed through the water"),
    ("v", "m/s", "estimated sway speed through the water"),
    ("w", "m/s", "estimated heave speed"),
    ("p", "rad/s", "estimated roll rate"),
    ("q", "rad/s", "estimated pitch rate"),
    ("r", "rad/s", "estimated yaw rate"),
    ("x_dp", "m", "north of the point above the platform (the DP point)"),
    ("y_dp", "m", "east of the DP point"),
    ("z_dp", "m", "depth step 1 holds: the DP plane's, or lower while the mission searches"),
    ("z_platform", "m", "depth of the platform"),
    ("v_wx", "m/s", "estimated current, north"),
    ("v_wy", "m/s", "estimated current, east"),
    ("eps", "m", "estimated horizontal distance to the DP point (sec. 4)"),
    ("gamma", "rad", "bearing of the DP point relative to the heading (sec. 4)"),
    ("seen", "", "1 when the camera sees the platform (or dead-reckons it), else 0"),
    ("e_u", "m", "visual error: the platform's offset ahead in F_r (sec. 6)"),
    ("e_v", "m", "visual error: starboard"),
    ("e_w", "m", "visual error: height above the platform"),
    ("unseen", "s", "time the camera has not seen the platform"),
    ("psi_ref", "rad", "heading step 2 holds, set at the switch (see the switch rule)"),
    ("V_w", "m/s", "estimated current speed, V^_w (sec. 4)"),
    ("psi_w", "rad", "estimated current direction (towards), psi^_w"),
    ("u_c", "m/s", "estimated current in the body frame, along x"),
    ("v_c", "m/s", "estimated current in the body frame, along y"),
    ("w_c", "m/s", "estimated current in the body frame, along z"),
    ("waited", "s", "time sec. 7's switch condition (near, seen, heading) has held"),
    ("var_x", "m^2", "the navigation filter's variance of x (0 outside the filtered mode)"),
    ("var_y", "m^2", "the navigation filter's variance of y"),
)
NOMINAL = (
    *((f"m_{i}{i}", "kg or kg m^2", f"nominal mass matrix, diagonal {i}") for i in range(1, 7)),
    *((f"d_{i}", "N s/m or N m s", f"nominal linear damping, axis {i}") for i in range(1, 7)),
    ("tau_u_max", "N", "surge force bound"),
    ("tau_w_max", "N", "heave force bound"),
    ("tau_p_max", "N m", "roll moment bound"),
    ("tau_r_max", "N m", "yaw moment bound"),
    ("m_zg", "kg m", "mass times the centre of gravity's depth below the origin"),
    ("zg_W", "N m", "restoring scale z_g W"),
)
TAU = (("tau_u", "N"), ("tau_w", "N"), ("tau_p", "N m"), ("tau_r", "N m"))
STEP1, STEP2, SWITCH, ABORT, CAMERA_HOOK = 1, 2, 3, 4, 5  # the hooks, as STATE.ctl_hook names them
NOT_FINITE = -(2**31)  # the status of a law whose demand is NaN or infinite (no plugin's own)
HOOKS = ("step-1 law", "step-2 law", "switch rule", "abort rule", "camera")
if (len(OBS), len(NOMINAL)) != (N_OBS, N_NOMINAL):
    raise ImportError("layout.N_OBS and N_NOMINAL must count OBS and NOMINAL")
_I = {name: i for i, (name, _, _) in enumerate(OBS)}
T, DT, PHASE, FIRST, Y, TARGET = _I["t"], _I["dt"], _I["phase"], _I["first"], _I["x"], _I["x_dp"]
CURRENT, EPS, SEEN, E, UNSEEN, PSI_REF = (
    _I["v_wx"],
    _I["eps"],
    _I["seen"],
    _I["e_u"],
    _I["unseen"],
    _I["psi_ref"],
)
V_W, NU_C, WAITED, VAR = _I["V_w"], _I["u_c"], _I["waited"], _I["var_x"]
# what an abort rule returns for each reason (core.layout.ABORT_*): 0 goes on
ABORT_CODES = (0, ABORT_PLUGIN, ABORT_LOST, ABORT_OFFSET, ABORT_TILT)


@dataclass(frozen=True)
class Hooks:
    """A compiled controller's hooks: numba cfuncs of sim.core.hooks.LAW (step1, step2) and RULE
    (switch, abort); a hook left None is the default (no demand; switch when sec. 7 says;
    never abort)."""

    step1: Any = None
    step2: Any = None
    switch: Any = None
    abort: Any = None


class PluginError(RuntimeError):
    """A plugin's hook returned an error status (or a rule an answer other than 0 or 1)."""

    def __init__(self, hook: str, status: int, t: float, why: str = ""):
        self.hook, self.status, self.t = hook, status, t
        said = f": {why}" if why else ""
        what = "a demand that is not a finite number" if status == NOT_FINITE else status
        if hook == HOOKS[CAMERA_HOOK - 1]:  # not the controller's: the rendered camera's
            super().__init__(f"the rendered camera failed at t = {t:g} s{said}")
            return
        super().__init__(f"the controller's {hook} returned {what} at t = {t:g} s{said}")


@njit
def views(obs, params, nominal, state, tau):
    """The arrays behind a law's pointers (tau: the demand it writes), for a plugin's cfunc:
    `o, p, n, x, tau = views(obs, params, nominal, state, tau)`."""
    return (
        carray(obs, N_OBS),
        carray(params, MAX_PARAMS),
        carray(nominal, N_NOMINAL),
        carray(state, MAX_STATE),
        carray(tau, 4),
    )


@njit
def rule_views(obs, params, nominal, state):
    """The arrays behind a rule's pointers."""
    return (
        carray(obs, N_OBS),
        carray(params, MAX_PARAMS),
        carray(nominal, N_NOMINAL),
        carray(state, MAX_STATE),
    )


@cfunc(LAW, cache=True)
def no_law(obs, params, nominal, state, tau):
    """The hook of a law a controller does not provide: no demand."""
    carray(tau, 4)[:] = 0.0
    return 0


@cfunc(RULE, cache=True)
def no_objection(obs, params, nominal, state):
    """The hook of a rule a controller does not provide: switch when sec. 7 says, never abort."""
    return 0


@cfunc(RULE, cache=True)
def ready(obs, params, nominal, state):
    return 1


NO_HOOKS = (no_law, no_law, ready, no_objection)  # step 1, step 2, switch, abort


def addresses(hooks: tuple) -> np.ndarray:
    """The hooks as the loop takes them: their C addresses, (4,) int64 (the objects must
    outlive the calls)."""
    return np.array([h.address for h in hooks], dtype=np.int64)


def _function_at(signature):
    """An intrinsic: the first-class function of that signature at a C address."""
    fnty = types.FunctionType(signature)

    @intrinsic
    def at(typingctx, addr):
        def codegen(context, builder, sig, args):
            f = cgutils.create_struct_proxy(fnty)(context, builder)
            void_p = context.get_value_type(types.voidptr)
            f.c_addr = builder.inttoptr(args[0], void_p)
            f.jit_addr = cgutils.get_null_value(void_p)  # a C function: called by c_addr
            f.py_addr = builder.ptrtoint(cgutils.get_null_value(void_p), void_p)
            return f._getvalue()

        return fnty(types.int64), codegen

    return at


law_at, rule_at, camera_at = _function_at(LAW), _function_at(RULE), _function_at(CAMERA)


@njit
def current_for_laws(c, s) -> tuple[float, float]:
    """(v_wx, v_wy), the NED current the laws are given: observer (19)'s, or, for the robust
    variant with current_estimate: filter, the navigation filter's (R9)."""
    if c.current_from_filter:
        return s.nav_X[6], s.nav_X[7]
    return s.v_wx, s.v_wy


@njit
def observe(c, s, sig, first: bool) -> None:
    """sig.ctl_obs: what a plugin is given this step, from estimates only."""
    o = sig.ctl_obs
    o[T], o[DT], o[PHASE], o[FIRST] = s.k * c.dt, c.dt, float(s.phase), 1.0 if first else 0.0
    for i in range(12):
        o[Y + i] = sig.y[i]
    o[TARGET], o[TARGET + 1], o[TARGET + 2] = c.platform[0], c.platform[1], s.z_hold
    o[TARGET + 3] = c.platform[2]
    o[CURRENT], o[CURRENT + 1] = current_for_laws(c, s)
    o[EPS], o[EPS + 1] = sig.eps, sig.gamma
    o[SEEN] = 1.0 if s.seen else 0.0
    for i in range(3):
        o[E + i] = s.e[i]
        o[NU_C + i] = sig.nu_c_hat[i]
    o[UNSEEN], o[PSI_REF] = s.unseen, s.psi_ref
    o[V_W], o[V_W + 1], o[WAITED] = sig.V_hat, sig.psi_w_hat, s.waited
    o[VAR], o[VAR + 1] = s.nav_P[0, 0], s.nav_P[1, 1]


@njit
def plugin_law(c, s, sig, addr: int) -> None:
    """A plugin's law of this step into sig.tau_cmd, and the channels it keeps in its state
    (its estimates and this step's alpha and z) into the loop's; a negative status ends the
    case."""
    docking = s.phase == DOCKING
    observe(c, s, sig, s.fresh2 if docking else s.fresh1)
    if docking:
        s.fresh2 = False
    else:
        s.fresh1 = False
    law = law_at(addr)
    if c.variant == PLUGIN:
        obs, params, nominal, x = _own_arrays(c, s, sig)
        tau = sig.ctl_tau.copy()
        status = law(obs.ctypes, params.ctypes, nominal.ctypes, x.ctypes, tau.ctypes)
        s.ctl_x[:] = x
        sig.ctl_tau[:] = tau
    else:
        status = law(
            sig.ctl_obs.ctypes,
            c.ctl_params.ctypes,
            c.ctl_nominal.ctypes,
            s.ctl_x.ctypes,
            sig.ctl_tau.ctypes,
        )
    if status == 0 and c.variant == PLUGIN:  # not the built-ins' (they run off a diverging state)
        for i in range(4):
            if not np.isfinite(sig.ctl_tau[i]):
                status = NOT_FINITE  # the plant would take it for the vehicle diverging
    if status != 0:
        hook_failed(c, s, STEP2 if docking else STEP1, status)
        return
    for i in range(4):
        sig.tau_cmd[i] = sig.ctl_tau[i]
    at = c.ctl_channels
    _kept(s.ctl_x, at[0], s.theta)
    _kept(s.ctl_x, at[1], s.theta_v)
    if docking:
        _kept(s.ctl_x, at[4], sig.alpha2)
        _kept(s.ctl_x, at[5], sig.z2)
    else:
        _kept(s.ctl_x, at[2], sig.alpha1)
        _kept(s.ctl_x, at[3], sig.z1)


@njit
def _own_arrays(c, s, sig) -> tuple:
    """What a plugin's hook is given, as arrays of its own (its state and demand written back
    after the call): reading or writing past them, as numpy's as_strided or a cfunc's carray
    can, reaches nothing of the loop's records, where the truth is. The built-ins, the core's
    own laws, are given the records' fields."""
    return sig.ctl_obs.copy(), c.ctl_params.copy(), c.ctl_nominal.copy(), s.ctl_x.copy()


@njit
def _kept(x: np.ndarray, at: int, out: np.ndarray) -> None:
    """A channel the plugin keeps at offset at of its state x (none where at < 0)."""
    if at >= 0:
        for i in range(out.shape[0]):
            out[i] = x[at + i]


@njit
def plugin_rule(c, s, sig, addr: int, hook: int) -> int:
    """A plugin's rule's answer: 0 or 1, or for an abort rule a reason of ABORT_CODES; any
    other ends the case. The switch rule is given the heading now as psi_ref, and may set
    the heading step 2 is to hold there (the loop takes it at the switch)."""
    observe(c, s, sig, False)
    if hook == SWITCH:
        sig.ctl_obs[PSI_REF] = sig.y[5]
    rule = rule_at(addr)
    if c.variant == PLUGIN:
        obs, params, nominal, x = _own_arrays(c, s, sig)
        answer = rule(obs.ctypes, params.ctypes, nominal.ctypes, x.ctypes)
        s.ctl_x[:] = x
        sig.ctl_obs[PSI_REF] = obs[PSI_REF]
    else:
        answer = rule(sig.ctl_obs.ctypes, c.ctl_params.ctypes, c.ctl_nominal.ctypes, s.ctl_x.ctypes)
    top = len(ABORT_CODES) - 1 if hook == ABORT else 1
    if answer < 0 or answer > top:
        hook_failed(c, s, hook, answer)
        return 0
    return answer


@njit
def hook_failed(c, s, hook: int, status: int) -> None:
    """A hook that failed ends the case (simulate_case raises: the case is an error)."""
    s.ctl_hook, s.ctl_error, s.end_t, s.phase = hook, status, s.k * c.dt, DONE
