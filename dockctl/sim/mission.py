"""The two-step mission (model.md sec. 7): per-case phase, switching, touchdown and outcome,
and the time loop that advances a whole batch of cases at once.

`simulate(scenarios, seeds)` is the entry point. Finished cases are frozen by a mask; every
array has the case axis first.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from dockctl.scenario import DOCKING_PARAMS, PREDOCK_PARAMS, Scenario
from dockctl.sim import camera, docking, predock
from dockctl.sim.frames import rot_zyx, wrap
from dockctl.sim.plant import rk4_step
from dockctl.vehicle import (
    ACTUATED_DOF,
    ACTUATORS,
    TAU_MAX,
    Plant,
    plant_params,
    true_docking_theta,
    true_predock_theta,
)

# Phases and outcomes are small integers inside the loop.
PREDOCK, DOCKING, DONE = 1, 2, 3
OUTCOMES = (
    "running",
    "docked",
    "positioned",
    "timeout",
    "target_lost",
    "diverged",
    "missed_platform",
    "hard_landing",
    "tilted_landing",
)
SUCCESS_OUTCOMES = frozenset({"docked", "positioned"})
_O = {name: i for i, name in enumerate(OUTCOMES)}
_STEPS = {"both": 0, "predock": 1, "docking": 2}
ABSURD_SPEED = 50.0  # |nu_r| component beyond which a case has diverged [m/s, rad/s]
ABSURD_DISTANCE = 1e4  # distance from the platform beyond which a case has diverged [m]
NOISE_CHUNK = 256
PAPER_INITIAL_CURRENT = (
    0.2,
    0.2,
)  # v^_w(0) of the paper's step-1 run [m/s]  # steps of measurement noise drawn at once per case

CHANNELS = (
    ("t", "s"),
    ("phase", "1 pre-docking, 2 docking, 3 done"),
    *((n, u) for n, u in zip(("x", "y", "z"), ("m",) * 3, strict=True)),
    *((n, "rad") for n in ("phi", "theta", "psi")),
    *((n, "m/s") for n in ("u_r", "v_r", "w")),
    *((n, "rad/s") for n in ("p", "q", "r")),
    *((n, "m/s") for n in ("u_g", "v_g", "w_g")),
    *((f"{a}_cmd", "N or N m") for a in ACTUATORS),
    *((a, "N or N m") for a in ACTUATORS),
    *((f"{a}_saturated", "0/1") for a in ACTUATORS),
    ("eps", "m"),
    ("gamma", "rad"),
    ("alpha_u", "m/s"),
    ("alpha_r", "rad/s"),
    ("z_u", "m/s"),
    ("z_r", "rad/s"),
    ("x_hat", "m"),
    ("y_hat", "m"),
    ("v_wx_hat", "m/s"),
    ("v_wy_hat", "m/s"),
    ("V_w_hat", "m/s"),
    ("psi_w_hat", "rad"),
    *((f"theta_hat_{p}", "SI") for p in PREDOCK_PARAMS),
    *((f"theta_v_hat_{p}", "SI") for p in DOCKING_PARAMS),
    ("e_u", "m"),
    ("e_v", "m"),
    ("e_w", "m"),
    ("alpha_u2", "m/s"),
    ("alpha_p", "rad/s"),
    ("alpha_w", "m/s"),
    ("z_u2", "m/s"),
    ("z_p", "rad/s"),
    ("z_w", "m/s"),
    ("target_seen", "0/1"),
    ("visible_points", "count"),
    ("residual_px", "px"),
)
CHANNEL_NAMES = tuple(name for name, _ in CHANNELS)


@dataclass
class Saturation:
    fraction: float  # of the case's control steps with |commanded| > bound
    duration_s: float
    peak_command: float  # max |commanded| [N or N m]


@dataclass
class CaseResult:
    """Outcome, running metrics and (when recorded) the trajectory of one case."""

    outcome: str
    success: bool
    end_time_s: float
    switch_time_s: float | None
    time_to_dock_s: float | None
    landing_offset_m: float | None
    touchdown_speed_mps: float | None
    max_roll_rad: float
    max_lateral_deviation_m: float
    saturation: dict[str, Saturation]
    diverged_step: int | None
    theta_true: np.ndarray  # (6,) step-1 reduced-model parameters of the truth
    theta_v_true: np.ndarray  # (8,)
    current_n: np.ndarray  # (2,) true current, NED [m/s]
    trajectory: dict[str, np.ndarray] | None = field(default=None, repr=False)


class Batch(NamedTuple):
    """Every per-case constant of a batch, built once from the scenarios."""

    n: int
    dt: np.ndarray
    n_steps: np.ndarray  # steps before the time limit
    steps_mode: np.ndarray  # 0 both, 1 predock only, 2 docking only
    predock_hold: np.ndarray
    plant: Plant
    v_c_n: np.ndarray  # (N, 3)
    platform: np.ndarray  # (N, 3) centre of the platform surface, NED
    Z_r: np.ndarray
    z_dp: np.ndarray  # depth of the DP plane
    x0: np.ndarray  # (N, 12)
    theta0: np.ndarray  # (N, 6)
    theta_v0: np.ndarray  # (N, 8)
    v_w0: np.ndarray  # (N, 2)
    obs_gains: predock.ObserverGains
    k1: predock.PredockGains
    k2: docking.DockingGains
    nav_sigma: np.ndarray  # (N, 12)
    cam: camera.CameraParams
    cam_enabled: np.ndarray
    dead_reckoning: np.ndarray
    frame_every: np.ndarray  # camera frame every this many control steps
    record_every: np.ndarray
    seeds: Sequence[int]
    # switching and success thresholds
    eps_switch: np.ndarray
    heading_tol: np.ndarray
    min_current: np.ndarray
    settle: np.ndarray
    max_offset: np.ndarray
    max_speed: np.ndarray
    max_tilt: np.ndarray
    blind_height: np.ndarray
    lost_timeout: np.ndarray


def _col(scenarios: Sequence[Scenario], get) -> np.ndarray:
    return np.array([get(s) for s in scenarios], dtype=float)


def _estimates(truth: np.ndarray, absolute: np.ndarray, errors: np.ndarray) -> np.ndarray:
    """Initial estimates: truth * (1 + error) where an error is given, else the absolute value."""
    return np.where(np.isnan(errors), absolute, truth * (1.0 + np.nan_to_num(errors)))


def _pattern(s: Scenario) -> np.ndarray:
    p = s.camera.pattern
    return camera.pattern_points(p.grid, p.span_m, p.nested_side_m)


def build_batch(scenarios: Sequence[Scenario], seeds: Sequence[int]) -> Batch:
    """Stack the scenarios' numbers into batched arrays (model.md symbols, SI units)."""
    S = scenarios
    n = len(S)
    dt = _col(S, lambda s: s.dt)
    plant = plant_params(
        _col(S, lambda s: s.vehicle.mass_error),
        _col(S, lambda s: s.vehicle.added_mass_error),
        _col(S, lambda s: s.vehicle.damping_error),
    )
    V_w = _col(S, lambda s: s.current.speed)
    psi_w = np.radians(_col(S, lambda s: s.current.direction_deg))
    v_c_n = np.stack([V_w * np.cos(psi_w), V_w * np.sin(psi_w), np.zeros(n)], axis=1)
    platform = np.stack(
        [_col(S, lambda s: s.platform.x), _col(S, lambda s: s.platform.y)]
        + [_col(S, lambda s: s.platform.depth_m)],
        axis=1,
    )
    Z_r = _col(S, lambda s: s.platform.z_r)
    z_dp = platform[:, 2] - Z_r
    x0 = np.zeros((n, 12))
    x0[:, 0] = platform[:, 0] + _col(S, lambda s: s.start.x)
    x0[:, 1] = platform[:, 1] + _col(S, lambda s: s.start.y)
    x0[:, 2] = z_dp + _col(S, lambda s: s.start.depth_offset)
    x0[:, 5] = np.radians(_col(S, lambda s: s.start.heading_deg))
    x0[:, 6] = _col(S, lambda s: s.start.u)
    x0[:, 7] = _col(S, lambda s: s.start.v)
    x0[:, 8] = _col(S, lambda s: s.start.w)

    def est(group: str, params: tuple[str, ...], truth: np.ndarray) -> np.ndarray:
        absolute = np.array([[getattr(getattr(s.estimates, group), p) for p in params] for s in S])
        err = np.array(
            [
                [np.nan if (v := getattr(getattr(s.estimates, f"{group}_error"), p)) is None else v]
                for s in S
                for p in params
            ],
            dtype=float,
        ).reshape(n, len(params))
        return _estimates(truth, absolute, err)

    theta0 = est("predock", PREDOCK_PARAMS, true_predock_theta(plant))
    theta_v0 = est("docking", DOCKING_PARAMS, true_docking_theta(plant))

    def gains(cls, group: str, names: tuple[str, ...], vector: str, vector_field: str):
        vals = {k: _col(S, lambda s, k=k: getattr(getattr(s, group), k)) for k in names}
        vals[vector] = np.array([getattr(getattr(s, group), vector_field) for s in S], float)
        return cls(**vals)

    k1 = gains(
        predock.PredockGains,
        "predock",
        ("k_u", "k_r", "k_tu", "k_tr", "k_z", "k_w", "k_phi", "k_p"),
        "Gamma",
        "adaptation",
    )
    k2 = gains(
        docking.DockingGains,
        "docking",
        ("k_eu", "k_ev", "k_ew", "k_tu2", "k_tw", "k_tp", "w_0", "k_psi", "k_rr"),
        "Gamma_v",
        "adaptation",
    )
    obs_gains = predock.ObserverGains(
        *(_col(S, lambda s, k=k: getattr(s.observer, k)) for k in predock.ObserverGains._fields)
    )
    nav_sigma = np.repeat(
        np.stack(
            [
                _col(S, lambda s: s.noise.position_m),
                _col(S, lambda s: s.noise.attitude_rad),
                _col(S, lambda s: s.noise.velocity_mps),
                _col(S, lambda s: s.noise.rate_radps),
            ],
            axis=1,
        ),
        3,
        axis=1,
    )
    patterns = [_pattern(s) for s in S]
    P = max(len(p) for p in patterns)
    points_n = np.zeros((n, P, 3))
    valid = np.zeros((n, P), bool)
    for i, pts in enumerate(patterns):
        points_n[i, : len(pts), :2] = pts + platform[i, :2]
        points_n[i, :, 2] = platform[i, 2]
        valid[i, : len(pts)] = True
    K = np.stack(
        [camera.intrinsics(s.camera.width_px, s.camera.height_px, s.camera.hfov_deg) for s in S]
    )
    cam = camera.CameraParams(
        K=K,
        K_inv=np.linalg.inv(K),
        width=_col(S, lambda s: s.camera.width_px),
        height=_col(S, lambda s: s.camera.height_px),
        points_n=points_n,
        points_valid=valid,
        features=camera.plane_features(points_n[:, :, :2] - platform[:, None, :2]),
        pixel_noise=_col(S, lambda s: s.camera.pixel_noise_px),
    )
    frame_rate = np.array([s.camera.frame_rate_hz or math.inf for s in S])
    return Batch(
        n=n,
        dt=dt,
        n_steps=np.ceil(_col(S, lambda s: s.time_limit_s) / dt - 1e-9).astype(int),
        steps_mode=np.array([_STEPS[s.steps] for s in S]),
        predock_hold=np.array([s.predock_hold for s in S]),
        plant=plant,
        v_c_n=v_c_n,
        platform=platform,
        Z_r=Z_r,
        z_dp=z_dp,
        x0=x0,
        theta0=theta0,
        theta_v0=theta_v0,
        v_w0=np.array(
            [
                s.observer.initial_current
                if s.observer.initial_current is not None
                else (v_c_n[i, :2] if s.steps == "docking" else PAPER_INITIAL_CURRENT)
                for i, s in enumerate(S)
            ],
            float,
        ),
        obs_gains=obs_gains,
        k1=k1,
        k2=k2,
        nav_sigma=nav_sigma,
        cam=cam,
        cam_enabled=np.array([s.camera.enabled for s in S]),
        dead_reckoning=np.array([s.camera.dead_reckoning for s in S]),
        frame_every=np.maximum(1, np.round(1.0 / (frame_rate * dt))).astype(int),
        record_every=np.maximum(
            1, np.round(1.0 / (_col(S, lambda s: s.record_rate_hz) * dt))
        ).astype(int),
        seeds=list(seeds),
        eps_switch=_col(S, lambda s: s.success.eps_switch_m),
        heading_tol=_col(S, lambda s: s.success.heading_tolerance_rad),
        min_current=_col(S, lambda s: s.success.min_current_mps),
        settle=_col(S, lambda s: s.success.settle_s),
        max_offset=_col(S, lambda s: s.success.landing_offset_m),
        max_speed=_col(S, lambda s: s.success.touchdown_speed_mps),
        max_tilt=_col(S, lambda s: s.success.tilt_rad),
        blind_height=_col(S, lambda s: s.success.blind_height_m),
        lost_timeout=_col(S, lambda s: s.success.lost_timeout_s),
    )


def _take(nt, idx):
    """The cases idx of a NamedTuple of batched arrays."""
    return type(nt)(*(a[idx] for a in nt))


class _Noise:
    """Per-case measurement noise, drawn in chunks from each case's own generator.

    A case's noise depends only on its seed and the step index, never on its batch.
    """

    def __init__(self, b: Batch):
        self.on = bool((b.nav_sigma > 0).any() or (b.cam.pixel_noise > 0).any())
        self.rngs = [np.random.default_rng(s) for s in b.seeds]
        self.P = b.cam.points_valid.sum(axis=1)
        self.shape = (b.n, NOISE_CHUNK, 12 + 2 * b.cam.points_valid.shape[1])
        self.chunk = np.zeros(self.shape)

    def at(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        j = k % NOISE_CHUNK
        if j == 0:
            for i, rng in enumerate(self.rngs):
                self.chunk[i, :, : 12 + 2 * self.P[i]] = rng.standard_normal(
                    (NOISE_CHUNK, 12 + 2 * self.P[i])
                )
        c = self.chunk[:, j]
        return c[:, :12], c[:, 12:].reshape(self.shape[0], -1, 2)


class _SeenCache(NamedTuple):
    """Last visibility mask (as bits) of each case and whether it was in general position."""

    key: np.ndarray  # (N,) int64, -1 before any frame
    ok: np.ndarray  # (N,) bool


def _sees(b: Batch, idx: np.ndarray, vis: np.ndarray, cache: _SeenCache) -> np.ndarray:
    """Target seen: the visible points contain 4 in general position (cached per mask)."""
    key = vis @ (1 << np.arange(vis.shape[1], dtype=np.int64))
    new = key != cache.key[idx]
    if new.any():
        j = idx[new]
        cache.ok[j] = camera.general_position(b.cam.features[j], vis[new].astype(float))
        cache.key[j] = key[new]
    return cache.ok[idx]


def _reference_image(b: Batch, idx: np.ndarray, psi_ref: np.ndarray):
    """Pattern pixels seen from the reference pose: level, above the platform, heading psi_ref."""
    z = np.zeros(len(idx))
    R = rot_zyx(z, z, psi_ref)
    pos = np.stack([b.platform[idx, 0], b.platform[idx, 1], b.z_dp[idx]], axis=1)
    return camera.project(b.cam.points_n[idx], R, pos, _take(b.cam, idx))


def _measure_visual_error(b, idx, x, ref_uv, ref_vis, pix_noise, cache):
    """(e, seen, visible count, residual [px]) from the camera image of the cases idx.

    x is the true state of those cases: the camera sees the world, not the navigation.
    """
    cam = _take(b.cam, idx)
    R = rot_zyx(x[:, 3], x[:, 4], x[:, 5])
    uv, vis = camera.project(cam.points_n, R, x[:, :3], cam)
    w = vis & ref_vis
    if pix_noise is not None:
        uv = uv + cam.pixel_noise[:, None, None] * pix_noise
    seen = _sees(b, idx, w, cache)
    G, residual = camera.fit_homography(ref_uv, uv, w.astype(float), seen)
    e = camera.visual_error(camera.euclidean_homography(G, cam), b.Z_r[idx])
    return e, seen, w.sum(axis=1), residual


def simulate(
    scenarios: Sequence[Scenario], seeds: Sequence[int] | None = None, record: bool = False
) -> list[CaseResult]:
    """Simulate a batch of missions at once; one CaseResult per scenario, in order.

    seeds drive the measurement noise (default: the case index). With record, every channel
    of CHANNELS is kept at each scenario's record rate.
    """
    if not scenarios:
        return []
    b = build_batch(scenarios, range(len(scenarios)) if seeds is None else seeds)
    with np.errstate(all="ignore"):
        return _run(b, record)


def _run(b: Batch, record: bool) -> list[CaseResult]:  # noqa: C901 - the loop reads as model.md
    N, dt, allc = b.n, b.dt, np.arange(b.n)
    x = b.x0.copy()
    obs = predock.ObserverState(x[:, 0].copy(), x[:, 1].copy(), b.v_w0[:, 0], b.v_w0[:, 1])
    theta, theta_v = b.theta0.copy(), b.theta_v0.copy()
    phase = np.where(b.steps_mode == 2, DOCKING, PREDOCK)
    outcome = np.zeros(N, int)
    alpha1_prev, alpha2_prev = np.zeros((N, 2)), np.zeros((N, 3))
    fresh1, fresh2 = phase == PREDOCK, phase == DOCKING
    settle = np.zeros(N)
    psi_ref = x[:, 5].copy()
    k2_start = np.zeros(N, int)
    P = b.cam.points_n.shape[1]
    ref_uv, ref_vis = np.zeros((N, P, 2)), np.zeros((N, P), bool)
    d0 = np.flatnonzero(fresh2)
    if d0.size:
        ref_uv[d0], ref_vis[d0] = _reference_image(b, d0, psi_ref[d0])
    e_est, e_dot_prev, unseen = np.zeros((N, 3)), np.zeros((N, 3)), np.zeros(N)
    nan = np.full(N, np.nan)
    positioned_t, switch_t, td_t, td_offset, td_speed = (nan.copy() for _ in range(5))
    end_t = np.zeros(N)
    diverged_step = np.full(N, -1)
    max_roll, max_lat = np.zeros(N), np.zeros(N)
    sat_steps, peak, ctl_steps = np.zeros((N, 4)), np.zeros((N, 4)), np.zeros(N)
    start_xy = x[:, :2].copy()
    to_target = b.platform[:, :2] - start_xy
    line_len = np.hypot(to_target[:, 0], to_target[:, 1])
    line_dir = to_target / np.where(line_len > 0, line_len, 1.0)[:, None]
    seen, n_vis, residual = np.zeros(N, bool), np.zeros(N), np.zeros(N)
    noise = _Noise(b)
    seen_cache = _SeenCache(np.full(N, -1, np.int64), np.zeros(N, bool))
    tau6 = np.zeros((N, 6))
    rows, row_masks = [], []

    def snapshot(t_now: np.ndarray, x_now: np.ndarray) -> np.ndarray:
        """One record row per case (N, len(CHANNELS)) of the loop's current signals."""
        R = rot_zyx(x_now[:, 3], x_now[:, 4], x_now[:, 5])
        nu_c = np.matmul(b.v_c_n[:, None, :], R)[:, 0, :]  # R^T v_c_n
        cols = [
            t_now, phase, *x_now.T, *(x_now[:, 6:9] + nu_c).T, *tau_cmd.T, *tau_app.T,
            *saturated.T, eps, gamma, *alpha1.T, z_u, z_r, *obs, V_hat, psi_w_hat, *theta.T,
            *theta_v.T, *e_est.T, *alpha2.T, *z2, seen, n_vis, residual,
        ]  # fmt: skip
        return np.stack([np.broadcast_to(np.asarray(c, float), (N,)) for c in cols], axis=1)

    for k in range(int(b.n_steps.max())):
        act = phase != DONE
        if not act.any():
            break
        t = k * dt
        pix_noise = None
        if noise.on:
            nav, pix_noise = noise.at(k)
            y = x + b.nav_sigma * nav
        else:
            y = x
        xm, ym, zm, phi, th, psi = y[:, :6].T
        u, v, w, p, q, r = y[:, 6:].T
        V_hat, psi_w_hat = predock.current_estimate(obs)
        # estimated current in the body frame, by the full measured attitude (roll matters)
        R_m = rot_zyx(phi, th, psi)
        nu_c_hat = R_m[:, 0, :] * obs.v_wx[:, None] + R_m[:, 1, :] * obs.v_wy[:, None]
        u_w, v_w = nu_c_hat[:, 0], nu_c_hat[:, 1]
        eps, gamma = predock.position_errors(xm, ym, psi, b.platform[:, 0], b.platform[:, 1])

        # --- switching (step 1 -> step 2 or positioned) --------------------------------------
        cand = np.flatnonzero(act & (phase == PREDOCK) & (eps < b.eps_switch))
        seen[:] = False
        if cand.size:
            R_c = rot_zyx(x[cand, 3], x[cand, 4], x[cand, 5])
            _, vis = camera.project(b.cam.points_n[cand], R_c, x[cand, :3], _take(b.cam, cand))
            seen[cand] = _sees(b, cand, vis, seen_cache) | ~b.cam_enabled[cand]
        heading_ok = (np.abs(wrap(psi - psi_w_hat - np.pi)) < b.heading_tol) | (
            V_hat < b.min_current
        )
        cond = seen & (eps < b.eps_switch) & heading_ok & (phase == PREDOCK) & act
        settle = np.where(cond, settle + dt, 0.0)
        ready = cond & (settle >= b.settle - 1e-9)
        positioned_t = np.where(ready & np.isnan(positioned_t), t, positioned_t)
        stop = ready & (b.steps_mode == 1) & ~b.predock_hold
        outcome[stop] = _O["positioned"]
        end_t[stop] = t[stop]
        phase[stop] = DONE
        go = np.flatnonzero(ready & (b.steps_mode == 0))
        if go.size:
            phase[go] = DOCKING
            switch_t[go] = t[go]
            psi_ref[go] = psi[go]
            theta_v[go] = b.theta_v0[go]
            fresh2[go] = True
            k2_start[go] = k
            ref_uv[go], ref_vis[go] = _reference_image(b, go, psi_ref[go])
        act = phase != DONE
        in1, in2 = act & (phase == PREDOCK), act & (phase == DOCKING)

        # --- step 2 visual error: a camera frame, else dead reckoning by its kinematics -------
        e_pred = np.where(fresh2[:, None], 0.0, e_est + dt[:, None] * e_dot_prev)
        frame = in2 & ((k - k2_start) % b.frame_every == 0)
        got = frame & ~b.cam_enabled
        e_meas = e_pred.copy()
        if got.any():
            g = np.flatnonzero(got)
            R_g = rot_zyx(x[g, 3], x[g, 4], x[g, 5])
            Pc = np.matmul((b.platform[g] - x[g, :3])[:, None, :], R_g)[:, 0, :]
            e_meas[g] = docking.geometric_error(Pc, b.Z_r[g])
        n_vis[:], residual[:] = 0.0, 0.0
        fi = np.flatnonzero(frame & b.cam_enabled)
        if fi.size:
            e_c, seen_c, n_vis[fi], residual[fi] = _measure_visual_error(
                b,
                fi,
                x[fi],
                ref_uv[fi],
                ref_vis[fi],
                None if pix_noise is None else pix_noise[fi],
                seen_cache,
            )
            got[fi] = seen_c
            e_meas[fi] = np.where(seen_c[:, None], e_c, e_pred[fi])
        seen = np.where(in2, got | (seen & ~frame), seen)
        lost_frame = frame & ~got
        unseen = np.where(lost_frame, unseen + dt, np.where(got, 0.0, unseen))
        e_est = np.where(in2[:, None], e_meas, e_est)

        # --- step 1 laws ------------------------------------------------------------------------
        alpha_u, alpha_r = predock.kinematic_law(eps, gamma, psi, v, V_hat, psi_w_hat, b.k1)
        alpha1 = np.stack([alpha_u, alpha_r], axis=1)
        alpha1_prev = np.where(fresh1[:, None], alpha1, alpha1_prev)
        a1_dot = (alpha1 - alpha1_prev) / dt[:, None]
        z_u, z_r = u - alpha_u, r - alpha_r
        tau_u1, tau_r1, theta_dot = predock.dynamic_law(
            theta, a1_dot[:, 0], a1_dot[:, 1], u, v, r, z_u, z_r, eps, gamma, b.k1
        )
        tau_w1, tau_p1 = predock.auxiliary_loops(zm, b.z_dp, w, phi, p, b.k1)

        # --- step 2 laws ------------------------------------------------------------------------
        alpha2 = np.stack(docking.kinematic_law(e_est, b.Z_r, v, p, u_w, v_w, b.k2), axis=1)
        alpha2_prev = np.where(fresh2[:, None], alpha2, alpha2_prev)
        a2_dot = (alpha2 - alpha2_prev) / dt[:, None]
        z2 = (u - alpha2[:, 0], p - alpha2[:, 1], w - alpha2[:, 2])
        tau_u2, tau_w2, tau_p2, theta_v_dot = docking.dynamic_law(
            theta_v, tuple(a2_dot.T), e_est, b.Z_r, u, v, w, p, phi, z2, b.k2
        )
        tau_r2 = docking.yaw_hold(psi, psi_ref, r, b.k2)

        tau_cmd = np.where(
            (phase == DOCKING)[:, None],
            np.stack([tau_u2, tau_w2, tau_p2, tau_r2], axis=1),
            np.stack([tau_u1, tau_w1, tau_p1, tau_r1], axis=1),
        )
        tau_cmd = np.where(act[:, None], tau_cmd, 0.0)
        tau_app = np.clip(tau_cmd, -TAU_MAX, TAU_MAX)
        saturated = np.abs(tau_cmd) > TAU_MAX

        # --- controller states (forward Euler) -------------------------------------------------
        theta = np.where(in1[:, None], theta + dt[:, None] * theta_dot, theta)
        theta_v = np.where(in2[:, None], theta_v + dt[:, None] * theta_v_dot, theta_v)
        alpha1_prev, alpha2_prev = alpha1, alpha2
        fresh1 = fresh1 & ~in1
        fresh2 = fresh2 & ~in2
        xy_dot_r = np.where(
            in2[:, None],
            np.matmul(R_m[:, :2, :], y[:, 6:9, None])[:, :, 0],
            np.stack([u * np.cos(psi) - v * np.sin(psi), u * np.sin(psi) + v * np.cos(psi)], 1),
        )
        obs_new = predock.observer_step(
            obs, b.obs_gains, xm, ym, xy_dot_r[:, 0], xy_dot_r[:, 1], dt
        )
        obs = predock.ObserverState(
            *(np.where(act, a, o) for a, o in zip(obs_new, obs, strict=True))
        )
        e_dot_prev = docking.error_rate(e_est, b.Z_r, y[:, 6:], nu_c_hat)

        # --- running metrics --------------------------------------------------------------------
        max_roll = np.where(act, np.maximum(max_roll, np.abs(x[:, 3])), max_roll)
        rel = x[:, :2] - start_xy
        lat = np.where(
            line_len > 0,
            np.abs(rel[:, 0] * line_dir[:, 1] - rel[:, 1] * line_dir[:, 0]),
            np.hypot(*rel.T),
        )
        max_lat = np.where(act, np.maximum(max_lat, lat), max_lat)
        sat_steps += saturated & act[:, None]
        peak = np.maximum(peak, np.abs(tau_cmd))
        ctl_steps += act

        if record:
            rec = act & (k % b.record_every == 0)
            if rec.any():
                rows.append(snapshot(t, x))
                row_masks.append(rec)

        # --- plant --------------------------------------------------------------------------------
        tau6[:, ACTUATED_DOF] = tau_app
        x_new = rk4_step(x, tau6, b.plant, b.v_c_n, dt)
        dist = np.hypot(x_new[:, 0] - b.platform[:, 0], x_new[:, 1] - b.platform[:, 1])
        bad = act & (
            ~np.isfinite(x_new).all(axis=1)
            | (np.abs(x_new[:, 6:]) > ABSURD_SPEED).any(axis=1)
            | (dist > ABSURD_DISTANCE)
        )
        outcome[bad] = _O["diverged"]
        diverged_step[bad] = k
        end_t[bad] = t[bad]
        phase[bad] = DONE
        moving = act & ~bad
        z_old = x[:, 2].copy()
        x = np.where(moving[:, None], x_new, x)

        # --- touchdown, loss of target, time limit ------------------------------------------
        z_plat = b.platform[:, 2]
        td = moving & (x[:, 2] >= z_plat)
        if td.any():
            frac = np.clip((z_plat - z_old) / np.where(x[:, 2] > z_old, x[:, 2] - z_old, 1.0), 0, 1)
            td_t = np.where(td, t + frac * dt, td_t)
            off = dist
            spd = (x[:, 2] - z_old) / dt
            td_offset = np.where(td, off, td_offset)
            td_speed = np.where(td, spd, td_speed)
            tilt = np.maximum(np.abs(x[:, 3]), np.abs(x[:, 4]))
            o = np.where(
                off > b.max_offset,
                _O["missed_platform"],
                np.where(
                    spd > b.max_speed,
                    _O["hard_landing"],
                    np.where(tilt > b.max_tilt, _O["tilted_landing"], _O["docked"]),
                ),
            )
            outcome[td] = o[td]
            end_t[td] = td_t[td]
            phase[td] = DONE
        height = z_plat - x[:, 2]
        lost = (phase == DOCKING) & (
            (unseen > b.lost_timeout + 1e-9) & (height > b.blind_height)
            | (lost_frame & ~b.dead_reckoning)
        )
        outcome[lost] = _O["target_lost"]
        end_t[lost] = t[lost] + dt[lost]
        phase[lost] = DONE
        timeout = (phase != DONE) & (k + 1 >= b.n_steps)
        held = timeout & ~np.isnan(positioned_t)
        outcome[timeout] = np.where(held, _O["positioned"], _O["timeout"])[timeout]
        end_t[timeout] = (t + dt)[timeout]
        phase[timeout] = DONE

        if record:
            finished = act & (phase == DONE)
            if finished.any():
                rows.append(snapshot(end_t, x))
                row_masks.append(finished)

    theta_true = true_predock_theta(b.plant)
    theta_v_true = true_docking_theta(b.plant)
    results = []
    rows_a = np.stack(rows) if rows else None
    masks_a = np.stack(row_masks) if row_masks else None
    for i in allc:
        name = OUTCOMES[outcome[i]]
        n_ctl = max(ctl_steps[i], 1.0)
        traj = None
        if record and rows_a is not None:
            sel = rows_a[masks_a[:, i], i, :]
            traj = {ch: sel[:, j].copy() for j, ch in enumerate(CHANNEL_NAMES)}
        results.append(
            CaseResult(
                outcome=name,
                success=name in SUCCESS_OUTCOMES,
                end_time_s=float(end_t[i]),
                switch_time_s=_opt(switch_t[i]),
                time_to_dock_s=_opt(td_t[i]) if name == "docked" else None,
                landing_offset_m=_opt(td_offset[i]),
                touchdown_speed_mps=_opt(td_speed[i]),
                max_roll_rad=float(max_roll[i]),
                max_lateral_deviation_m=float(max_lat[i]),
                saturation={
                    a: Saturation(
                        fraction=float(sat_steps[i, j] / n_ctl),
                        duration_s=float(sat_steps[i, j] * dt[i]),
                        peak_command=float(peak[i, j]),
                    )
                    for j, a in enumerate(ACTUATORS)
                },
                diverged_step=None if diverged_step[i] < 0 else int(diverged_step[i]),
                theta_true=theta_true[i],
                theta_v_true=theta_v_true[i],
                current_n=b.v_c_n[i, :2],
                trajectory=traj,
            )
        )
    return results


def _opt(v: float) -> float | None:
    return None if np.isnan(v) else float(v)
