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

from dockctl.scenario import Scenario
from dockctl.sim import phases
from dockctl.sim.control import control
from dockctl.sim.frames import rot_zyx
from dockctl.sim.jit import njit
from dockctl.sim.layout import (
    DOCKING,
    DONE,
    NOISE_CHUNK,
    OUTCOMES,
    SIGNALS,
    STATE,
)
from dockctl.sim.navigation import Noise
from dockctl.sim.pack import pack
from dockctl.sim.result import (
    CHANNEL_NAMES,
    CHANNELS,
    SUCCESS_OUTCOMES,
    CaseResult,
    Saturation,
)
from dockctl.vehicle import ACTUATORS

N_CHANNELS = len(CHANNELS)


@njit
def step(c, s, sig, nav: np.ndarray, pixels: np.ndarray, rec: np.ndarray) -> None:
    """One control step of the mission, phase by phase (see sim.phases)."""
    record = rec.shape[0] > 0
    phases.measure(c, s, sig, nav)
    phases.switch(c, s, sig)
    if s.phase == DONE:
        return  # positioned: step 1 alone ends as soon as the switch condition holds
    phases.see(c, s, sig, pixels, record)
    control(c, s, sig)
    phases.actuate(c, sig)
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
def run_steps(c, s, sig, nav: np.ndarray, pixels: np.ndarray, k_end: int, rec: np.ndarray):
    """Steps from s.k until k_end or the mission's end. nav (NOISE_CHUNK, 12) and pixels
    (NOISE_CHUNK, PMAX, 2) are the noise of the chunk that holds the steps (or empty)."""
    no_nav, no_pixels = np.empty(0), np.empty((0, 2))
    while s.k < k_end and s.phase != DONE:
        j = s.k % NOISE_CHUNK
        step(
            c,
            s,
            sig,
            nav[j] if nav.shape[0] else no_nav,
            pixels[j] if pixels.shape[0] else no_pixels,
            rec,
        )
        s.k += 1


@njit
def record_row(c, s, sig, t: float, R: np.ndarray, rec: np.ndarray) -> None:
    """One row of CHANNELS: the state x(t), this step's signals and the estimates."""
    row = rec[s.n_rec]
    s.n_rec += 1
    row[0], row[1] = t, s.phase
    row[2:14] = s.x
    for j in range(3):  # ground velocity: nu_r + R^T v_c_n
        row[14 + j] = s.x[6 + j] + R[0, j] * c.v_c_n[0] + R[1, j] * c.v_c_n[1]
    row[17:21], row[21:25], row[25:29] = sig.tau_cmd, sig.tau, sig.saturated
    row[29], row[30] = sig.eps, sig.gamma
    row[31:33], row[33:35] = sig.alpha1, sig.z1
    row[35], row[36], row[37], row[38] = s.x_hat, s.y_hat, s.v_wx, s.v_wy
    row[39], row[40] = sig.V_hat, sig.psi_w_hat
    row[41:47], row[47:55] = s.theta, s.theta_v
    row[55:58], row[58:61], row[61:64] = s.e, sig.alpha2, sig.z2
    row[64], row[65], row[66] = s.seen, sig.n_vis, sig.residual


def simulate(
    scenarios: Sequence[Scenario], seeds: Sequence[int] | None = None, record: bool = False
) -> list[CaseResult]:
    """Simulate missions, one CaseResult per scenario, in order.

    seeds drive the measurement noise (default: the case index). With record, every channel
    of CHANNELS is kept at each scenario's record rate.
    """
    seeds = range(len(scenarios)) if seeds is None else seeds
    return simulate_packed(pack(scenarios), seeds, record)


def simulate_packed(consts: np.ndarray, seeds: Sequence[int], record: bool) -> list[CaseResult]:
    """simulate() for constants already packed (sim.pack)."""
    return [simulate_case(c, seed, record) for c, seed in zip(consts, seeds, strict=True)]


def simulate_case(c: np.void, seed: int, record: bool = False) -> CaseResult:
    """One mission from its packed constants c and its seed."""
    s, sig = np.zeros(1, STATE)[0], np.zeros(1, SIGNALS)[0]
    noise = Noise(c, seed)
    s["heading_bias"] = noise.heading_bias(c)
    phases.start(c, s)
    n_rows = int(c["n_steps"]) // int(c["record_every"]) + 2 if record else 0
    rec = np.zeros((n_rows, N_CHANNELS))
    n_steps = int(c["n_steps"])
    if not noise.any:
        run_steps(c, s, sig, noise.NONE_NAV, noise.NONE_PIXELS, n_steps, rec)
    while s["phase"] != DONE:
        chunk = int(s["k"]) // NOISE_CHUNK
        k_end = min((chunk + 1) * NOISE_CHUNK, n_steps)
        sees = s["phase"] == DOCKING or phases.may_switch_within(c, s, k_end - int(s["k"]))
        pixels = noise.pixels(chunk) if sees else noise.NONE_PIXELS
        run_steps(c, s, sig, noise.navigation(chunk), pixels, k_end, rec)
    return _result(c, s, rec[: s["n_rec"]] if record else None)


def _result(c: np.void, s: np.void, rows: np.ndarray | None) -> CaseResult:
    name = OUTCOMES[s["outcome"]]
    n_ctl = max(float(s["ctl_steps"]), 1.0)
    return CaseResult(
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
        saturation={
            a: Saturation(
                fraction=float(s["sat_steps"][j] / n_ctl),
                duration_s=float(s["sat_steps"][j] * c["dt"]),
                peak_command=float(s["peak"][j]),
            )
            for j, a in enumerate(ACTUATORS)
        },
        diverged_step=None if s["diverged_step"] < 0 else int(s["diverged_step"]),
        theta_true=c["theta_true"].copy(),
        theta_v_true=c["theta_v_true"].copy(),
        current_n=c["v_c_n"][:2].copy(),
        final_state=s["x"].copy(),
        trajectory=None
        if rows is None
        else {ch: rows[:, j].copy() for j, ch in enumerate(CHANNEL_NAMES)},
    )


def _opt(v: float) -> float | None:
    return None if math.isnan(v) else float(v)


def warm() -> None:
    """Compile the core (or load it from numba's cache): a short mission of each kind."""
    s = Scenario(time_limit_s=0.05, camera={"pixel_noise_px": 0.5}, noise={"position_m": 0.01})
    simulate([s, s.model_copy(update={"steps": "docking"})], record=True)
