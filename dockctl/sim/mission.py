"""The two-step mission (model.md sec. 7): per-case phase, switching, touchdown and outcome,
and the time loop that advances a whole batch of cases at once.

`simulate(scenarios, seeds)` is the entry point. Every array has the case axis first. The
loop keeps the cases in step 2 in the first rows, so that the camera and each step's law work
on one slice of rows; finished cases are frozen by a mask until they are dropped.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, fields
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
    take_plant,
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
# The ZYX Euler kinematics is singular at 90 deg of pitch: a vehicle pitched that far has
# tumbled, and its trajectory from there on depends on round-off, not on the model [rad].
ABSURD_PITCH = 0.5 * math.pi
NOISE_CHUNK = 256  # steps of measurement noise drawn at once per case
COMPACT_EVERY = 10  # steps between checks for finished cases to drop
COMPACT_BELOW = 0.95  # drop them once fewer than this share of the arrays is still running
PAPER_INITIAL_CURRENT = (0.2, 0.2)  # v^_w(0) of the paper's step-1 run [m/s]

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
    points_n = np.zeros((n, 3, P))
    valid = np.zeros((n, P), bool)
    for i, pts in enumerate(patterns):
        points_n[i, :2, : len(pts)] = (pts + platform[i, :2]).T
        points_n[i, 2, :] = platform[i, 2]
        valid[i, : len(pts)] = True
    size = np.stack(
        [_col(S, lambda s: s.camera.width_px), _col(S, lambda s: s.camera.height_px)], 1
    )
    cam = camera.CameraParams(
        f=_col(S, lambda s: camera.focal_length(s.camera.width_px, s.camera.hfov_deg)),
        centre=0.5 * size,
        size=size,
        points_n=points_n,
        points_valid=valid,
        features=camera.plane_features(points_n[:, :2].transpose(0, 2, 1) - platform[:, None, :2]),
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
    """The cases idx (indices, or a slice for views) of a NamedTuple of batched arrays."""
    return type(nt)(*(a[idx] for a in nt))


def _span(mask: np.ndarray) -> slice:
    """The shortest slice of rows that holds every True of mask (empty when there is none)."""
    i = np.flatnonzero(mask)
    return slice(int(i[0]), int(i[-1]) + 1) if i.size else slice(0, 0)


def _where(rows, new: np.ndarray) -> np.ndarray:
    """Indices of the rows (indices or a slice) selected by the mask new over them."""
    return np.flatnonzero(new) + rows.start if isinstance(rows, slice) else rows[new]


class _Noise:
    """Per-case measurement noise in chunks of NOISE_CHUNK steps.

    Chunk c of a case comes from its own generator seeded by (case seed, stream, c), so the
    noise of a step depends only on the case's seed and the step index, never on the batch;
    and pixel noise is drawn only for the chunks a case spends in step 2.
    """

    def __init__(self, b: Batch):
        # Rows of the loop map to slots of the arrays below: reordering or dropping rows only
        # remaps them, so the chunks already drawn are never copied.
        self.slot = np.arange(b.n)
        self.seeds = list(b.seeds)
        self.nav_on = (b.nav_sigma > 0).any(axis=1)
        self.pix_sigma = b.cam.pixel_noise
        self.P = b.cam.points_valid.sum(axis=1)
        n, P = b.n, b.cam.points_valid.shape[1]
        # step-major, so that one step's noise of every case is one block
        self.nav = np.zeros((NOISE_CHUNK, n, 12)) if self.nav_on.any() else None
        self.pix = np.zeros((NOISE_CHUNK, n, 2, P)) if (self.pix_sigma > 0).any() else None
        self.pix_chunk = np.full(n, -1)

    def take(self, idx: np.ndarray) -> _Noise:
        out = object.__new__(_Noise)
        out.__dict__.update(self.__dict__)
        out.slot = self.slot[idx]
        return out

    def _draw(self, i: int, stream: int, chunk: int, width: int) -> np.ndarray:
        rng = np.random.default_rng([self.seeds[i], stream, chunk])
        return rng.standard_normal((NOISE_CHUNK, width))

    def navigation(self, k: int) -> np.ndarray | None:
        """Unit navigation noise of step k, (N, 12), or None when no case has any."""
        if self.nav is None:
            return None
        if k % NOISE_CHUNK == 0:
            for i in self.slot[self.nav_on[self.slot]]:
                self.nav[:, i] = self._draw(i, 0, k // NOISE_CHUNK, 12)
        return self.nav[k % NOISE_CHUNK][self.slot]

    def pixels(self, k: int, rows: np.ndarray | slice) -> np.ndarray | None:
        """Pixel noise [px] of step k for the given rows, (2, P, rows), or None."""
        if self.pix is None:
            return None
        chunk = k // NOISE_CHUNK
        slots = self.slot[rows]
        for i in slots[(self.pix_sigma[slots] > 0) & (self.pix_chunk[slots] != chunk)]:
            P = int(self.P[i])
            draw = self._draw(i, 1, chunk, 2 * P).reshape(NOISE_CHUNK, P, 2)
            self.pix[:, i, :, :P] = self.pix_sigma[i] * draw.transpose(0, 2, 1)
            self.pix_chunk[i] = chunk
        return self.pix[k % NOISE_CHUNK][slots].transpose(1, 2, 0)  # a view: the camera adds it


class _SeenCache(NamedTuple):
    """Last visibility mask (as bits) of each case and whether it was in general position."""

    key: np.ndarray  # (N,) int64, -1 before any frame
    ok: np.ndarray  # (N,) bool


class _RefCache(NamedTuple):
    """The normalised reference side of each case's DLT, for the matched-point mask key."""

    key: np.ndarray  # (N,) int64, -1 when stale (before a frame, after a new reference)
    F: np.ndarray  # (N, P, 6)
    c: np.ndarray  # (N, 2)
    s: np.ndarray  # (N,)


def _mask_key(vis: np.ndarray) -> np.ndarray:
    """The visibility masks (P, N) as bits, (N,)."""
    return (1 << np.arange(len(vis), dtype=np.int64)) @ vis


def _sees(b: Batch, idx: np.ndarray, vis: np.ndarray, cache: _SeenCache, key=None) -> np.ndarray:
    """Target seen: the visible points (P, N) contain 4 in general position (cached per mask)."""
    key = _mask_key(vis) if key is None else key
    new = key != cache.key[idx]
    if new.any():
        j = _where(idx, new)
        cache.ok[j] = camera.general_position(b.cam.features[j], vis[:, new].T.astype(float))
        cache.key[j] = key[new]
    return cache.ok[idx]


def _reference(
    idx: np.ndarray, ref_uv: np.ndarray, w: np.ndarray, key: np.ndarray, cache: _RefCache
) -> camera.Normalised:
    """camera.normalise of the reference pixels ref_uv (N, 2, P) of the cases idx weighted by
    w (P, N), recomputed only where the mask changed."""
    new = key != cache.key[idx]
    if new.any():
        j = _where(idx, new)
        F, c, cache.s[j] = camera.normalise(ref_uv[new].transpose(1, 2, 0), w[:, new])
        cache.F[j], cache.c[j] = F, c.T
        cache.key[j] = key[new]
    return camera.Normalised(cache.F[idx], cache.c[idx].T, cache.s[idx])


def _reference_image(b: Batch, idx: np.ndarray, psi_ref: np.ndarray):
    """Pattern pixels seen from the reference pose: level, above the platform, heading psi_ref."""
    z = np.zeros(len(idx))
    R = rot_zyx(z, z, psi_ref)
    pos = np.stack([b.platform[idx, 0], b.platform[idx, 1], b.z_dp[idx]], axis=1)
    uv, vis = camera.project(_take(b.cam, idx), R, pos)
    return uv.transpose(2, 0, 1), vis.T  # stored with the case axis first


def _measure_visual_error(
    b, idx, x, ref_uv, ref_vis, pix_noise, seen_cache, ref_cache, rms, R=None
):
    """(e, seen, visible count, residual [px] or None) from the camera image of the cases idx.

    x is the true state of those cases, R its rotation if known: the camera sees the world,
    not the navigation. pix_noise is pixel noise [px] (2, P, N). The visible count and the
    reprojection residual are only computed when rms is set (they are only ever recorded).
    """
    cam = _take(b.cam, idx)
    R = rot_zyx(x[:, 3], x[:, 4], x[:, 5]) if R is None else R
    uv, vis = camera.project(cam, R, x[:, :3])
    w = vis & ref_vis.T
    if pix_noise is not None:
        uv = uv + pix_noise
    key = _mask_key(w)
    seen = _sees(b, idx, w, seen_cache, key)
    wf = w.astype(float)
    ref = _reference(idx, ref_uv, wf, key, ref_cache)
    h = camera.fit_homography(ref, uv, wf, seen)
    e = camera.visual_error(camera.euclidean_homography(h, cam), b.Z_r[idx])
    if not rms:
        return e, seen, None, None
    return e, seen, w.sum(axis=0), np.where(seen, camera.reprojection_rms(h, ref, uv, wf), 0.0)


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


@dataclass
class _Loop:
    """Per-case state carried from one step to the next; row i is case orig[i] of the batch."""

    orig: np.ndarray  # index of each row in the batch as given
    x: np.ndarray  # (N, 12) true state
    obs: predock.ObserverState
    theta: np.ndarray  # (N, 6) theta^
    theta_v: np.ndarray  # (N, 8) theta^_v
    phase: np.ndarray
    outcome: np.ndarray
    alpha1_prev: np.ndarray  # (alpha_u, alpha_r) of the previous step
    alpha2_prev: np.ndarray  # (alpha_u2, alpha_p, alpha_w)
    fresh1: np.ndarray  # first step of a phase: alpha_dot = 0
    fresh2: np.ndarray
    settle: np.ndarray  # time the switch condition has held [s]
    psi_ref: np.ndarray
    k2_start: np.ndarray  # step at which step 2 began
    ref_uv: np.ndarray  # (N, 2, P) reference image
    ref_vis: np.ndarray
    e_est: np.ndarray  # (N, 3) visual error in use
    e_dot_prev: np.ndarray
    unseen: np.ndarray  # time the target has not been seen [s]
    seen: np.ndarray
    n_vis: np.ndarray
    residual: np.ndarray
    seen_cache: _SeenCache
    ref_cache: _RefCache
    positioned_t: np.ndarray
    switch_t: np.ndarray
    td_t: np.ndarray
    td_offset: np.ndarray
    td_speed: np.ndarray
    end_t: np.ndarray
    diverged_step: np.ndarray
    max_roll: np.ndarray
    max_lat: np.ndarray
    sat_steps: np.ndarray  # (N, 4)
    peak: np.ndarray  # (N, 4)
    ctl_steps: np.ndarray
    start_xy: np.ndarray
    line_len: np.ndarray
    line_dir: np.ndarray
    tau6: np.ndarray
    noise: _Noise

    @classmethod
    def start(cls, b: Batch) -> _Loop:
        N = b.n
        x = b.x0.copy()
        phase = np.where(b.steps_mode == 2, DOCKING, PREDOCK)
        P = b.cam.points_n.shape[2]
        ref_uv, ref_vis = np.zeros((N, 2, P)), np.zeros((N, P), bool)
        d0 = np.flatnonzero(phase == DOCKING)
        if d0.size:
            ref_uv[d0], ref_vis[d0] = _reference_image(b, d0, x[d0, 5])
        to_target = b.platform[:, :2] - x[:, :2]
        line_len = np.hypot(to_target[:, 0], to_target[:, 1])
        nan = np.full(N, np.nan)
        return cls(
            orig=np.arange(N),
            x=x,
            obs=predock.ObserverState(x[:, 0].copy(), x[:, 1].copy(), b.v_w0[:, 0], b.v_w0[:, 1]),
            theta=b.theta0.copy(),
            theta_v=b.theta_v0.copy(),
            phase=phase,
            outcome=np.zeros(N, int),
            alpha1_prev=np.zeros((N, 2)),
            alpha2_prev=np.zeros((N, 3)),
            fresh1=phase == PREDOCK,
            fresh2=phase == DOCKING,
            settle=np.zeros(N),
            psi_ref=x[:, 5].copy(),
            k2_start=np.zeros(N, int),
            ref_uv=ref_uv,
            ref_vis=ref_vis,
            e_est=np.zeros((N, 3)),
            e_dot_prev=np.zeros((N, 3)),
            unseen=np.zeros(N),
            seen=np.zeros(N, bool),
            n_vis=np.zeros(N),
            residual=np.zeros(N),
            seen_cache=_SeenCache(np.full(N, -1, np.int64), np.zeros(N, bool)),
            ref_cache=_RefCache(
                np.full(N, -1, np.int64), np.zeros((N, P, 6)), np.zeros((N, 2)), np.ones(N)
            ),
            positioned_t=nan.copy(),
            switch_t=nan.copy(),
            td_t=nan.copy(),
            td_offset=nan.copy(),
            td_speed=nan.copy(),
            end_t=np.zeros(N),
            diverged_step=np.full(N, -1),
            max_roll=np.zeros(N),
            max_lat=np.zeros(N),
            sat_steps=np.zeros((N, 4)),
            peak=np.zeros((N, 4)),
            ctl_steps=np.zeros(N),
            start_xy=x[:, :2].copy(),
            line_len=line_len,
            line_dir=to_target / np.where(line_len > 0, line_len, 1.0)[:, None],
            tau6=np.zeros((N, 6)),
            noise=_Noise(b),
        )

    def take(self, idx: np.ndarray) -> _Loop:
        """The state of rows idx only, in that order."""
        out = {}
        for f in fields(self):
            v = getattr(self, f.name)
            out[f.name] = (
                v.take(idx)
                if isinstance(v, _Noise)
                else (_take(v, idx) if isinstance(v, tuple) else v[idx])
            )
        return _Loop(**out)


def _take_batch(b: Batch, idx: np.ndarray) -> Batch:
    """The constants of the cases idx of a batch."""
    out = {}
    for name, v in zip(b._fields, b, strict=True):
        if name == "n":
            out[name] = len(idx)
        elif name == "plant":
            out[name] = take_plant(v, idx)
        elif name == "seeds":
            out[name] = [v[i] for i in idx]
        elif isinstance(v, tuple):
            out[name] = _take(v, idx)
        else:
            out[name] = v[idx]
    return Batch(**out)


def _run(b: Batch, record: bool) -> list[CaseResult]:
    """The time loop over a batch; finished cases are frozen, then dropped from the arrays."""
    s = _Loop.start(b)
    results: dict[int, CaseResult] = {}
    records: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []  # (orig, row, mask) each
    reorder = True  # at the start and after each switch to step 2

    def snapshot(t_now: np.ndarray, x_now: np.ndarray, R: np.ndarray | None = None) -> np.ndarray:
        """One record row per case (N, len(CHANNELS)) of the loop's current signals; R is the
        rotation of x_now when known."""
        R = rot_zyx(x_now[:, 3], x_now[:, 4], x_now[:, 5]) if R is None else R
        nu_c = np.matmul(b.v_c_n[:, None, :], R)[:, 0, :]  # R^T v_c_n
        blocks = [
            t_now, s.phase, x_now, x_now[:, 6:9] + nu_c, tau_cmd, tau_app, saturated,
            eps, gamma, alpha1, z1, *s.obs, V_hat, psi_w_hat, s.theta,
            s.theta_v, s.e_est, alpha2, z2, s.seen, s.n_vis, s.residual,
        ]  # fmt: skip
        return np.concatenate([a if a.ndim == 2 else a[:, None] for a in blocks], axis=1)

    for k in range(int(b.n_steps.max())):
        act = s.phase != DONE
        if not act.any():
            break
        rows = None  # the rows to keep, in their new order, when they change
        if k % COMPACT_EVERY == 0 and act.sum() <= COMPACT_BELOW * len(act) - 4:
            _collect(b, s, np.flatnonzero(~act), results)
            rows = np.flatnonzero(act)
        if reorder:
            # cases that have entered step 2 move to the front, so that each step's work is
            # on a slice of rows
            reorder = False
            order = np.arange(len(act)) if rows is None else rows
            later = ((b.steps_mode != 2) & np.isnan(s.switch_t))[order]  # not yet in step 2
            if (later[:-1] > later[1:]).any():
                rows = order[np.argsort(later, kind="stable")]
        if rows is not None:
            s, b, act = s.take(rows), _take_batch(b, rows), act[rows]
        dt = b.dt
        t = k * dt
        nav = s.noise.navigation(k)
        y = s.x if nav is None else s.x + b.nav_sigma * nav
        xm, ym, zm, phi, th, psi = y[:, :6].T
        u, v, w, p, q, r = y[:, 6:].T
        V_hat, psi_w_hat = predock.current_estimate(s.obs)
        # estimated current in the body frame, by the full measured attitude (roll matters)
        R_m = rot_zyx(phi, th, psi)
        nu_c_hat = R_m[:, 0, :] * s.obs.v_wx[:, None] + R_m[:, 1, :] * s.obs.v_wy[:, None]
        u_w, v_w = nu_c_hat[:, 0], nu_c_hat[:, 1]
        pre = act & (s.phase == PREDOCK)
        eps = gamma = None  # step 1's position errors, needed by step 1 and by the records
        if record or pre.any():
            eps, gamma = predock.position_errors(xm, ym, psi, b.platform[:, 0], b.platform[:, 1])

        # --- switching (step 1 -> step 2 or positioned) --------------------------------------
        if pre.any():
            sw = _span(pre)  # the rows that span the cases in step 1
            pre = pre[sw]
            near = pre & (eps[sw] < b.eps_switch[sw])
            s.seen[sw][pre] = False  # step 2 keeps its last frame's verdict between frames
            cand = np.flatnonzero(near) + sw.start
            if cand.size:
                R_c = rot_zyx(s.x[cand, 3], s.x[cand, 4], s.x[cand, 5])
                _, vis = camera.project(_take(b.cam, cand), R_c, s.x[cand, :3])
                s.seen[cand] = _sees(b, cand, vis, s.seen_cache) | ~b.cam_enabled[cand]
            heading_ok = (np.abs(wrap(psi[sw] - psi_w_hat[sw] - np.pi)) < b.heading_tol[sw]) | (
                V_hat[sw] < b.min_current[sw]
            )
            cond = s.seen[sw] & near & heading_ok
            s.settle[sw] = np.where(cond, s.settle[sw] + dt[sw], 0.0)
            ready = cond & (s.settle[sw] >= b.settle[sw] - 1e-9)
            s.positioned_t[sw] = np.where(
                ready & np.isnan(s.positioned_t[sw]), t[sw], s.positioned_t[sw]
            )
            stop = np.flatnonzero(ready & (b.steps_mode[sw] == 1) & ~b.predock_hold[sw]) + sw.start
            s.outcome[stop] = _O["positioned"]
            s.end_t[stop] = t[stop]
            s.phase[stop] = DONE
            go = np.flatnonzero(ready & (b.steps_mode[sw] == 0)) + sw.start
            if go.size:
                s.phase[go] = DOCKING
                reorder = True
                s.switch_t[go] = t[go]
                s.psi_ref[go] = psi[go]
                s.theta_v[go] = b.theta_v0[go]
                s.fresh2[go] = True
                s.k2_start[go] = k
                s.ref_uv[go], s.ref_vis[go] = _reference_image(b, go, s.psi_ref[go])
                s.ref_cache.key[go] = -1
        act = s.phase != DONE
        in1, in2 = act & (s.phase == PREDOCK), act & (s.phase == DOCKING)

        # --- step 2 visual error: a camera frame, else dead reckoning by its kinematics -------
        e_pred = np.where(s.fresh2[:, None], 0.0, s.e_est + dt[:, None] * s.e_dot_prev)
        frame = in2 & ((k - s.k2_start) % b.frame_every == 0)
        got = frame & ~b.cam_enabled
        e_meas = e_pred.copy()
        if got.any():
            g = np.flatnonzero(got)
            R_g = rot_zyx(s.x[g, 3], s.x[g, 4], s.x[g, 5])
            Pc = np.matmul((b.platform[g] - s.x[g, :3])[:, None, :], R_g)[:, 0, :]
            e_meas[g] = docking.geometric_error(Pc, b.Z_r[g])
        if record:
            s.n_vis[:], s.residual[:] = 0.0, 0.0
        look = frame & b.cam_enabled
        if look.any():
            frame_rows = _span(look)  # one slice (views, no copies) unless these rows are scattered
            if 2 * np.count_nonzero(look) < frame_rows.stop - frame_rows.start:
                frame_rows = np.flatnonzero(look)
            e_c, seen_c, n_vis, residual = _measure_visual_error(
                b,
                frame_rows,
                s.x[frame_rows],
                s.ref_uv[frame_rows],
                s.ref_vis[frame_rows],
                s.noise.pixels(k, frame_rows),
                s.seen_cache,
                s.ref_cache,
                record,
                None if nav is not None else R_m[frame_rows],  # without noise, R_m is the truth
            )
            seen_c = seen_c & look[frame_rows]  # (a view of the cache for a slice)
            if record:
                s.n_vis[frame_rows] = np.where(look[frame_rows], n_vis, 0.0)
                s.residual[frame_rows] = np.where(look[frame_rows], residual, 0.0)
            got[frame_rows] |= seen_c
            e_meas[frame_rows] = np.where(seen_c[:, None], e_c, e_meas[frame_rows])
        s.seen = np.where(in2, got | (s.seen & ~frame), s.seen)
        lost_frame = frame & ~got
        s.unseen = np.where(lost_frame, s.unseen + dt, np.where(got, 0.0, s.unseen))
        s.e_est = np.where(in2[:, None], e_meas, s.e_est)

        # --- the control law of each case's step, on the rows that span its cases ----------
        # (and its controller states by forward Euler); a law no case is in is skipped
        N = len(act)
        tau_cmd = np.zeros((N, 4))
        if record:  # the laws' inner signals, only ever recorded
            alpha1, z1, alpha2, z2 = (np.zeros((N, m)) for m in (2, 2, 3, 3))
        r1 = _span(in1)
        m1 = in1[r1, None]
        if m1.size:
            k1 = _take(b.k1, r1)
            a1 = np.stack(
                predock.kinematic_law(
                    eps[r1], gamma[r1], psi[r1], v[r1], V_hat[r1], psi_w_hat[r1], k1
                ),
                axis=1,
            )
            a1_dot = (a1 - np.where(s.fresh1[r1, None], a1, s.alpha1_prev[r1])) / dt[r1, None]
            z_u, z_r = u[r1] - a1[:, 0], r[r1] - a1[:, 1]
            tau_u1, tau_r1, theta_dot = predock.dynamic_law(
                s.theta[r1],
                a1_dot[:, 0],
                a1_dot[:, 1],
                u[r1],
                v[r1],
                r[r1],
                z_u,
                z_r,
                eps[r1],
                gamma[r1],
                k1,
            )
            tau_w1, tau_p1 = predock.auxiliary_loops(zm[r1], b.z_dp[r1], w[r1], phi[r1], p[r1], k1)
            tau_cmd[r1] = np.where(m1, np.stack([tau_u1, tau_w1, tau_p1, tau_r1], axis=1), 0.0)
            s.alpha1_prev[r1] = np.where(m1, a1, s.alpha1_prev[r1])
            s.theta[r1] = np.where(m1, s.theta[r1] + dt[r1, None] * theta_dot, s.theta[r1])
            if record:
                alpha1[r1] = np.where(m1, a1, 0.0)
                z1[r1] = np.where(m1, np.stack([z_u, z_r], axis=1), 0.0)
        r2 = _span(in2)
        m2 = in2[r2, None]
        if m2.size:
            k2 = _take(b.k2, r2)
            e2 = s.e_est[r2]
            a2 = np.stack(
                docking.kinematic_law(e2, b.Z_r[r2], v[r2], p[r2], u_w[r2], v_w[r2], k2), axis=1
            )
            a2_dot = (a2 - np.where(s.fresh2[r2, None], a2, s.alpha2_prev[r2])) / dt[r2, None]
            dz2 = (u[r2] - a2[:, 0], p[r2] - a2[:, 1], w[r2] - a2[:, 2])
            tau_u2, tau_w2, tau_p2, theta_v_dot = docking.dynamic_law(
                s.theta_v[r2],
                tuple(a2_dot.T),
                e2,
                b.Z_r[r2],
                u[r2],
                v[r2],
                w[r2],
                p[r2],
                phi[r2],
                dz2,
                k2,
            )
            tau_r2 = docking.yaw_hold(psi[r2], s.psi_ref[r2], r[r2], k2)
            tau2 = np.stack([tau_u2, tau_w2, tau_p2, tau_r2], axis=1)
            tau_cmd[r2] = np.where(m2, tau2, tau_cmd[r2])
            s.alpha2_prev[r2] = np.where(m2, a2, s.alpha2_prev[r2])
            s.theta_v[r2] = np.where(m2, s.theta_v[r2] + dt[r2, None] * theta_v_dot, s.theta_v[r2])
            if record:
                alpha2[r2] = np.where(m2, a2, 0.0)
                z2[r2] = np.where(m2, np.stack(dz2, axis=1), 0.0)
        tau_app = np.minimum(np.maximum(tau_cmd, -TAU_MAX), TAU_MAX)  # (np.clip is slower)
        saturated = np.abs(tau_cmd) > TAU_MAX
        s.fresh1 = s.fresh1 & ~in1
        s.fresh2 = s.fresh2 & ~in2
        x_dot_r, y_dot_r = _horizontal_rate(R_m, u, v, w, psi, in2)
        # a finished case's state is frozen and its thrust zero, so the observer and the
        # running maxima below need no mask: nothing of a finished case is read again
        s.obs = predock.observer_step(s.obs, b.obs_gains, xm, ym, x_dot_r, y_dot_r, dt)
        if m2.size:
            s.e_dot_prev[r2] = docking.error_rate(s.e_est[r2], b.Z_r[r2], y[r2, 6:], nu_c_hat[r2])

        # --- running metrics --------------------------------------------------------------------
        s.max_roll = np.maximum(s.max_roll, np.abs(s.x[:, 3]))
        rel = s.x[:, :2] - s.start_xy
        lat = np.where(
            s.line_len > 0,
            np.abs(rel[:, 0] * s.line_dir[:, 1] - rel[:, 1] * s.line_dir[:, 0]),
            np.hypot(*rel.T),
        )
        s.max_lat = np.maximum(s.max_lat, lat)
        s.sat_steps += saturated
        s.peak = np.maximum(s.peak, np.abs(tau_cmd))
        s.ctl_steps += act

        if record:
            rec = act & (k % b.record_every == 0)
            if rec.any():
                records.append((s.orig, snapshot(t, s.x, R_m if nav is None else None), rec))

        # --- plant --------------------------------------------------------------------------------
        s.tau6[:, ACTUATED_DOF] = tau_app
        x_new = rk4_step(s.x, s.tau6, b.plant, b.v_c_n, dt)
        dist = np.hypot(x_new[:, 0] - b.platform[:, 0], x_new[:, 1] - b.platform[:, 1])
        bad = act & (
            ~np.isfinite(x_new).all(axis=1)
            | (np.abs(x_new[:, 6:]) > ABSURD_SPEED).any(axis=1)
            | (dist > ABSURD_DISTANCE)
            | (np.abs(x_new[:, 4]) >= ABSURD_PITCH)
        )
        s.outcome[bad] = _O["diverged"]
        s.diverged_step[bad] = k
        s.end_t[bad] = t[bad]
        s.phase[bad] = DONE
        moving = act & ~bad
        z_old = s.x[:, 2].copy()
        s.x = np.where(moving[:, None], x_new, s.x)

        # --- touchdown, loss of target, time limit ------------------------------------------
        z_plat = b.platform[:, 2]
        td = moving & (s.x[:, 2] >= z_plat)
        if td.any():
            frac = np.clip(
                (z_plat - z_old) / np.where(s.x[:, 2] > z_old, s.x[:, 2] - z_old, 1.0), 0, 1
            )
            s.td_t = np.where(td, t + frac * dt, s.td_t)
            spd = (s.x[:, 2] - z_old) / dt
            s.td_offset = np.where(td, dist, s.td_offset)
            s.td_speed = np.where(td, spd, s.td_speed)
            tilt = np.maximum(np.abs(s.x[:, 3]), np.abs(s.x[:, 4]))
            o = np.select(
                [dist > b.max_offset, spd > b.max_speed, tilt > b.max_tilt],
                [_O["missed_platform"], _O["hard_landing"], _O["tilted_landing"]],
                _O["docked"],
            )
            s.outcome[td] = o[td]
            s.end_t[td] = s.td_t[td]
            s.phase[td] = DONE
        height = z_plat - s.x[:, 2]
        lost = (s.phase == DOCKING) & (
            (s.unseen > b.lost_timeout + 1e-9) & (height > b.blind_height)
            | (lost_frame & ~b.dead_reckoning)
        )
        s.outcome[lost] = _O["target_lost"]
        s.end_t[lost] = t[lost] + dt[lost]
        s.phase[lost] = DONE
        timeout = (s.phase != DONE) & (k + 1 >= b.n_steps)
        held = timeout & ~np.isnan(s.positioned_t)
        s.outcome[timeout] = np.where(held, _O["positioned"], _O["timeout"])[timeout]
        s.end_t[timeout] = (t + dt)[timeout]
        s.phase[timeout] = DONE

        if record:
            finished = act & (s.phase == DONE)
            if finished.any():
                records.append((s.orig, snapshot(s.end_t, s.x), finished))

    _collect(b, s, np.arange(len(s.orig)), results)
    if record:
        _attach_trajectories(results, records)
    return [results[i] for i in range(len(results))]


def _horizontal_rate(R, u, v, w, psi, in2) -> tuple[np.ndarray, np.ndarray]:
    """NED horizontal rate of the relative velocity for the observer (see observer_step):
    rows 0 and 1 of R nu_r in step 2, (19)'s level form in step 1 (only what is needed)."""
    full = planar = None
    if in2.any():
        full = [R[:, i, 0] * u + R[:, i, 1] * v + R[:, i, 2] * w for i in (0, 1)]
    if not in2.all():
        c, s_ = np.cos(psi), np.sin(psi)
        planar = [u * c - v * s_, u * s_ + v * c]
    if planar is None:
        return full[0], full[1]
    if full is None:
        return planar[0], planar[1]
    return np.where(in2, full[0], planar[0]), np.where(in2, full[1], planar[1])


def _attach_trajectories(results: dict[int, CaseResult], rows: list) -> None:
    """Give each result its recorded rows (in time order) as one array per channel."""
    orig = np.concatenate([o[mask] for o, _, mask in rows] or [np.zeros(0, int)])
    data = np.concatenate([r[mask] for _, r, mask in rows] or [np.zeros((0, len(CHANNELS)))])
    order = np.argsort(orig, kind="stable")
    bounds = np.searchsorted(orig[order], np.arange(len(results) + 1))
    data = data[order]
    for i, r in results.items():
        a = data[bounds[i] : bounds[i + 1]]
        r.trajectory = {ch: a[:, j].copy() for j, ch in enumerate(CHANNEL_NAMES)}


def _collect(b: Batch, s: _Loop, idx: np.ndarray, results: dict[int, CaseResult]) -> None:
    """Store the CaseResult of rows idx of the loop state under their batch index."""
    theta_true, theta_v_true = true_predock_theta(b.plant), true_docking_theta(b.plant)
    for i in idx:
        results[int(s.orig[i])] = _result(b, s, i, theta_true[i], theta_v_true[i])


def _result(
    b: Batch, s: _Loop, i: int, theta_true: np.ndarray, theta_v_true: np.ndarray
) -> CaseResult:
    """The CaseResult of row i of the loop state."""
    name = OUTCOMES[s.outcome[i]]
    n_ctl = max(s.ctl_steps[i], 1.0)
    return CaseResult(
        outcome=name,
        success=name in SUCCESS_OUTCOMES,
        end_time_s=float(s.end_t[i]),
        switch_time_s=_opt(s.switch_t[i]),
        time_to_dock_s=_opt(s.td_t[i]) if name == "docked" else None,
        landing_offset_m=_opt(s.td_offset[i]),
        touchdown_speed_mps=_opt(s.td_speed[i]),
        max_roll_rad=float(s.max_roll[i]),
        max_lateral_deviation_m=float(s.max_lat[i]),
        saturation={
            a: Saturation(
                fraction=float(s.sat_steps[i, j] / n_ctl),
                duration_s=float(s.sat_steps[i, j] * b.dt[i]),
                peak_command=float(s.peak[i, j]),
            )
            for j, a in enumerate(ACTUATORS)
        },
        diverged_step=None if s.diverged_step[i] < 0 else int(s.diverged_step[i]),
        theta_true=theta_true,
        theta_v_true=theta_v_true,
        current_n=b.v_c_n[i, :2],
    )


def _opt(v: float) -> float | None:
    return None if np.isnan(v) else float(v)
