"""The two-step mission (model.md sec. 7): one case, one compiled loop over its steps.

`simulate(scenarios, seeds, record)` is the entry point: it packs each scenario's constants
once (sim.pack), then runs each case on its own through `run_steps`, so that a case's result
depends only on its scenario and its seed. Measurement noise is drawn in chunks of
NOISE_CHUNK steps between calls of the loop (sim.navigation); a case without noise runs in one
call. With record, each step due at the record rate writes one row of CHANNELS.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from dockctl.campaign.propulsion import MAX_THRUSTERS, THRUSTER_NAMES
from dockctl.campaign.scenario import DOCKING_PARAMS, PREDOCK_PARAMS, Scenario
from dockctl.sim import phases, sea
from dockctl.sim.control import control
from dockctl.sim.frames import rot_zyx
from dockctl.sim.hooks import HOOKS, PluginError
from dockctl.sim.jit import njit
from dockctl.sim.layout import (
    DOCKING,
    DONE,
    NAV_FILTERED,
    NOISE_CHUNK,
    SIGNALS,
    STATE,
    VARIANTS,
)
from dockctl.sim.navigation import Noise
from dockctl.sim.pack import pack
from dockctl.sim.result import (
    CHANNEL_NAMES,
    CHANNELS,
    OUTCOMES,
    SAMPLE_CHANNELS,
    SUCCESS_OUTCOMES,
    CaseResult,
    Saturation,
    margins,
)
from dockctl.sim.vehicle import ACTUATORS

N_CHANNELS = len(CHANNELS)
BUILTIN = {code: name for name, code in VARIANTS.items()}


@njit
def step(c, s, sig, nav, pixels, current, fails, rec: np.ndarray, h) -> None:
    """One control step of the mission, phase by phase (see sim.phases); h: a plugin's
    hooks (sim.hooks)."""
    record = rec.shape[0] > 0
    sea.advance(c, s, current)
    phases.measure(c, s, sig, nav, fails)
    phases.switch(c, s, sig, fails, h)
    if s.phase == DONE:
        return  # positioned: step 1 alone ends as soon as the switch condition holds
    phases.see(c, s, sig, pixels, fails, record)
    phases.abandon(c, s, sig, h)
    control(c, s, sig, h)
    phases.actuate(c, s, sig)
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


# Where record_row writes each signal: columns of the channel table (sim.result.CHANNELS).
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
    for j in range(3):  # ground velocity: nu_r + R^T v_c
        row[_NU_G + j] = s.x[6 + j] + R[0, j] * s.v_c[0] + R[1, j] * s.v_c[1]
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
    if c.nav_mode == NAV_FILTERED:  # the filter's state X and covariance P (sim.navfilter)
        row[_NAV + 9], row[_NAV + 10] = s.nav_X[6], s.nav_X[7]
        for i in range(8):
            row[_NAV_SD + i] = math.sqrt(max(s.nav_P[i, i], 0.0))
        row[_BIAS], row[_BIAS + 1] = math.sqrt(max(s.nav_P[8, 8], 0.0)), s.nav_X[8]
    row[_BIAS + 2] = s.heading_bias
    row[_SAMPLES : _SAMPLES + len(SAMPLE_CHANNELS)] = s.samples


def simulate(
    scenarios: Sequence[Scenario], seeds: Sequence[int] | None = None, record: bool = False
) -> list[CaseResult]:
    """Simulate missions, one CaseResult per scenario, in order.

    seeds drive the measurement noise (default: the case index). With record, every channel
    of CHANNELS is kept at each scenario's record rate.
    """
    from dockctl.sim import plugins

    seeds = range(len(scenarios)) if seeds is None else seeds
    consts = pack(scenarios)
    return [
        plugins.simulate(c, seed, record, s.control.variant)
        for c, seed, s in zip(consts, seeds, scenarios, strict=True)
    ]


def simulate_packed(consts: np.ndarray, seeds: Sequence[int], record: bool) -> list[CaseResult]:
    """simulate() for constants already packed (sim.pack)."""
    return [simulate_case(c, seed, record) for c, seed in zip(consts, seeds, strict=True)]


# The entry points from Python take one-record arrays, not records: numba checks a record
# argument's type at every call (46 us), an array's in one (1 us).


@njit
def _start(cs, ss) -> None:
    phases.start(cs[0], ss[0])


@njit
def _run_steps(cs, ss, sigs, nav, pixels, current, fails, k_end: int, rec, h) -> None:
    run_steps(cs[0], ss[0], sigs[0], nav, pixels, current, fails, k_end, rec, h)


@njit
def _may_switch_within(cs, ss, n: int) -> bool:
    return phases.may_switch_within(cs[0], ss[0], n)


ENTRY_POINTS = (_start, _run_steps, _may_switch_within)  # what Python calls of the core


def simulate_case(
    c: np.void, seed: int, record: bool = False, hooks: np.ndarray | None = None
) -> CaseResult:
    """One mission from its packed constants c and its seed; hooks: its controller's
    addresses (sim.hooks, sim.plugins.Loaded), those of its built-in variant by default."""
    if hooks is None:
        from dockctl.sim import plugins

        hooks = plugins.load(BUILTIN[int(c["variant"])]).addresses
    cs, ss, sigs = np.array([c]), np.zeros(1, STATE), np.zeros(1, SIGNALS)
    rows = fly(cs, ss, sigs, seed, record, hooks)
    return _result(cs, ss, rows)


def fly(
    cs: np.ndarray,
    ss: np.ndarray,
    sigs: np.ndarray,
    seed: int,
    record: bool,
    hooks: np.ndarray,
    plan: tuple | None = None,
) -> np.ndarray | None:
    """One mission on one-record arrays (a case's constants, a zero state and signals: views
    into a batch's arrays will do), its end in ss[0]; its recorded rows, with record; plan:
    its noise plan (sim.navigation.noise_plans), where a batch made them at once. A
    plugin's hook that fails raises PluginError."""
    c, s = cs[0], ss[0]
    noise = Noise(c, seed, plan)
    s["heading_bias"] = noise.heading_bias()
    s["first_fix"] = noise.first_fix()
    s["cur_dev"] = noise.current_start()
    s["occluded"] = noise.occluded()
    _start(cs, ss)
    n_rows = int(c["n_steps"]) // int(c["record_every"]) + 2 if record else 0
    rec = np.zeros((n_rows, N_CHANNELS))
    n_steps = int(c["n_steps"])
    if not noise.any:
        none = noise.NONE_NAV
        _run_steps(cs, ss, sigs, none, noise.NONE_PIXELS, none, none, n_steps, rec, hooks)
    while s["phase"] != DONE:
        chunk = int(s["k"]) // NOISE_CHUNK
        k_end = min((chunk + 1) * NOISE_CHUNK, n_steps)
        rows = k_end - chunk * NOISE_CHUNK  # the steps of the chunk the mission can reach
        sees = s["phase"] == DOCKING or _may_switch_within(cs, ss, k_end - int(s["k"]))
        pixels = noise.pixels(chunk, rows) if sees else noise.NONE_PIXELS
        nav, current = noise.navigation(chunk, rows), noise.current(chunk, rows)
        fails = noise.fails(chunk, rows)
        _run_steps(cs, ss, sigs, nav, pixels, current, fails, k_end, rec, hooks)
    if s["ctl_error"]:
        raise PluginError(HOOKS[s["ctl_hook"] - 1], int(s["ctl_error"]), float(s["end_t"]))
    return rec[: s["n_rec"]] if record else None


def _result(cs: np.ndarray, ss: np.ndarray, rows: np.ndarray | None) -> CaseResult:
    """The result of the case whose constants and end state are the records of cs and ss."""
    c, s = cs[0], ss[0]
    name = OUTCOMES[s["outcome"]]
    r = CaseResult(
        outcome=name,
        success=name in SUCCESS_OUTCOMES,
        end_time_s=float(s["end_t"]),
        switch_time_s=_opt(s["switch_t"]),
        time_to_dock_s=_opt(s["td_t"]) if name == "docked" else None,
        landing_offset_m=_opt(s["td_offset"]),
        touchdown_speed_mps=_opt(s["td_speed"]),
        max_roll_rad=float(s["max_roll"]),
        max_pitch_rad=float(s["max_pitch"]),
        max_lateral_deviation_m=float(s["max_lat"]),
        energy_j=float(s["energy"]),
        attempts=int(s["attempts"]),
        saturation=_saturation(c, s),
        diverged_step=None if s["diverged_step"] < 0 else int(s["diverged_step"]),
        theta_true=c["theta_true"].copy(),
        theta_v_true=c["theta_v_true"].copy(),
        current_n=c["v_c_n"][:2].copy(),
        final_state=s["x"].copy(),
        trajectory=None
        if rows is None
        else {ch: rows[:, j].copy() for j, ch in enumerate(CHANNEL_NAMES)},
    )
    r.margins = {m: _opt(v[0]) for m, v in margins(cs, ss).items()}
    return r


def _saturation(c: np.void, s: np.void) -> dict[str, Saturation]:
    """Each axis's saturation and, with thrusters (model.md sec. 2.2), each thruster's."""
    n_ctl, dt = max(float(s["ctl_steps"]), 1.0), c["dt"]
    steps = [(a, s["sat_steps"][j], s["peak"][j]) for j, a in enumerate(ACTUATORS)]
    if c["thr_on"]:
        n = int(c["n_thr"])
        steps += [(THRUSTER_NAMES[j], s["thr_sat_steps"][j], s["thr_peak"][j]) for j in range(n)]
    return {
        name: Saturation(fraction=float(k / n_ctl), duration_s=float(k * dt), peak_command=float(p))
        for name, k, p in steps
    }


def _opt(v: float) -> float | None:
    return None if math.isnan(v) else float(v)


def warm() -> None:
    """Compile the core (or load it from numba's cache): a short mission of each kind."""
    s = Scenario(time_limit_s=0.05, camera={"pixel_noise_px": 0.5}, noise={"position_m": 0.01})
    simulate([s, s.model_copy(update={"steps": "docking"})], record=True)
