"""Per-case constants packed once from a scenario (sim.layout.CONSTANTS), in model.md symbols."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from dockctl.scenario import DOCKING_PARAMS, PREDOCK_PARAMS, Scenario
from dockctl.sim.layout import CONSTANTS, PMAX, STEP_MODES, VARIANTS
from dockctl.vehicle import (
    TAU_MAX,
    damping,
    mass_matrix,
    restoring_scale,
    true_docking_theta,
    true_predock_theta,
)

PAPER_INITIAL_CURRENT = (0.2, 0.2)  # v^_w(0) of the paper's step-1 run [m/s]


def focal_length(width: float, hfov_deg: float) -> float:
    """f [px] of a pinhole camera with horizontal field of view hfov_deg."""
    return 0.5 * width / np.tan(0.5 * np.radians(hfov_deg))


def pattern_points(grid: int, span: float, nested_side: float) -> np.ndarray:
    """Pattern in the platform plane, centred on the platform, (P, 2) [m]: grid + nested square."""
    g = np.linspace(-0.5 * span, 0.5 * span, grid)
    pts = [np.array([(a, b) for a in g for b in g])]
    if nested_side > 0:
        s = 0.5 * nested_side
        pts.append(np.array([(-s, -s), (-s, s), (s, -s), (s, s)]))
    return np.concatenate(pts)


def pack(scenarios: Sequence[Scenario]) -> np.ndarray:
    """The constants of each scenario, one CONSTANTS record each, (N,)."""
    out = np.zeros(len(scenarios), CONSTANTS)
    for rec, s in zip(out, scenarios, strict=True):
        _mission(rec, s)
        _plant(rec, s)
        _estimates(rec, s)
        _gains(rec, s)
        _camera(rec, s)
    return out


def _mission(c: np.void, s: Scenario) -> None:
    c["dt"] = s.dt
    c["n_steps"] = math.ceil(s.time_limit_s / s.dt - 1e-9)
    c["steps_mode"] = STEP_MODES[s.steps]
    c["predock_hold"] = s.predock_hold
    c["variant"] = VARIANTS["paper"]
    pf = s.platform
    c["platform"] = (pf.x, pf.y, pf.depth_m)
    c["Z_r"] = pf.z_r
    c["z_dp"] = pf.depth_m - pf.z_r
    st = s.start
    c["x0"][:6] = (pf.x + st.x, pf.y + st.y, c["z_dp"] + st.depth_offset, 0.0, 0.0, 0.0)
    c["x0"][5] = math.radians(st.heading_deg)
    c["x0"][6:9] = (st.u, st.v, st.w)
    n = s.noise
    c["nav_sigma"] = np.repeat([n.position_m, n.attitude_rad, n.velocity_mps, n.rate_radps], 3)
    ok = s.success
    c["eps_switch"], c["heading_tol"] = ok.eps_switch_m, ok.heading_tolerance_rad
    c["min_current"], c["settle"] = ok.min_current_mps, ok.settle_s
    c["max_offset"], c["max_speed"] = ok.landing_offset_m, ok.touchdown_speed_mps
    c["max_tilt"], c["blind_height"] = ok.tilt_rad, ok.blind_height_m
    c["lost_timeout"] = ok.lost_timeout_s
    c["max_attitude"] = math.inf if ok.max_attitude_rad is None else ok.max_attitude_rad
    c["record_every"] = max(1, round(1.0 / (s.record_rate_hz * s.dt)))


def _plant(c: np.void, s: Scenario) -> None:
    """The truth model (sec. 2) and the current."""
    v = s.vehicle
    M = mass_matrix(v.mass_error, v.added_mass_error)
    c["M"], c["M_inv"] = M, np.linalg.inv(M)
    c["D"] = damping(v.damping_error)
    c["zg_W"] = restoring_scale(v.mass_error)
    c["tau_max"] = TAU_MAX
    psi_w = math.radians(s.current.direction_deg)
    c["v_c_n"] = (s.current.speed * math.cos(psi_w), s.current.speed * math.sin(psi_w), 0.0)
    c["theta_true"] = true_predock_theta(M, c["D"])
    c["theta_v_true"] = true_docking_theta(M, c["D"])


def _initial(truth: np.ndarray, absolute, errors, params: tuple[str, ...]) -> np.ndarray:
    """Initial estimates: truth * (1 + error) where an error is given, else the absolute value."""
    out = np.array([getattr(absolute, p) for p in params], float)
    for i, p in enumerate(params):
        if (err := getattr(errors, p)) is not None:
            out[i] = truth[i] * (1.0 + err)
    return out


def _estimates(c: np.void, s: Scenario) -> None:
    e = s.estimates
    c["theta0"] = _initial(c["theta_true"], e.predock, e.predock_error, PREDOCK_PARAMS)
    c["theta_v0"] = _initial(c["theta_v_true"], e.docking, e.docking_error, DOCKING_PARAMS)
    if s.observer.initial_current is not None:
        c["v_w0"] = s.observer.initial_current
    else:  # a step-2-only mission assumes that step 1 has converged
        c["v_w0"] = c["v_c_n"][:2] if s.steps == "docking" else PAPER_INITIAL_CURRENT


def _gains(c: np.void, s: Scenario) -> None:
    o, k1, k2 = s.observer, s.predock, s.docking
    for name in ("k_ox1", "k_oy1", "k_ox2", "k_oy2"):
        c[name] = getattr(o, name)
    for name in ("k_u", "k_r", "k_tu", "k_tr", "k_z", "k_w", "k_phi", "k_p"):
        c[name] = getattr(k1, name)
    c["Gamma"] = k1.adaptation
    for name in ("k_eu", "k_ev", "k_ew", "k_tu2", "k_tw", "k_tp", "w_0", "k_psi", "k_rr"):
        c[name] = getattr(k2, name)
    c["Gamma_v"] = k2.adaptation


def _camera(c: np.void, s: Scenario) -> None:
    cam = s.camera
    pts = pattern_points(cam.pattern.grid, cam.pattern.span_m, cam.pattern.nested_side_m)
    if len(pts) > PMAX:
        raise ValueError(f"a pattern of {len(pts)} points: at most {PMAX}")
    c["cam_enabled"], c["dead_reckoning"] = cam.enabled, cam.dead_reckoning
    c["f"] = focal_length(cam.width_px, cam.hfov_deg)
    c["size"] = (cam.width_px, cam.height_px)
    c["centre"] = (0.5 * cam.width_px, 0.5 * cam.height_px)
    c["n_points"] = len(pts)
    c["pattern"][: len(pts)] = pts
    c["pixel_noise"] = cam.pixel_noise_px
    rate = cam.frame_rate_hz or math.inf
    c["frame_every"] = max(1, round(1.0 / (rate * s.dt)))
