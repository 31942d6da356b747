"""Which pattern points a camera frame detects (model.md secs. 6, 6.1, 6.2): occlusion hides
some, attenuating water lowers each point's contrast C = C_0 exp(-c r) and with it the chance
that it is detected and the precision of its pixels, and a few detections are outliers; or,
for the rendered camera (sec. 6.4), what a real detector finds in the frame drawn. c is the
case's constants record.
"""

from __future__ import annotations

import math

import numpy as np

from dockctl.sim.core import sea
from dockctl.sim.core.hooks import CAMERA_HOOK, camera_at, hook_failed
from dockctl.sim.core.jit import njit
from dockctl.sim.core.layout import FRAME_FAIL, PMAX, POINT_OUTLIER

N_POSE = 19  # what the camera hook is given: t, position (3), R (9), ground velocity, rates


@njit
def contrast(c, pos: np.ndarray, i: int) -> float:
    """C = C_0 exp(-c r) of pattern point i seen from pos, r its range (sec. 6.1)."""
    d0 = c.pattern[i, 0] + c.platform[0] - pos[0]
    d1 = c.pattern[i, 1] + c.platform[1] - pos[1]
    d2 = c.platform[2] - pos[2]
    return c.det_contrast * math.exp(-c.water_c * math.sqrt(d0 * d0 + d1 * d1 + d2 * d2))


@njit
def detection_probability(c, C: float) -> float:
    """P(C + sigma_C n > C_t), n a unit normal: a point of contrast C is detected (sec. 6.1)."""
    return 0.5 * math.erfc((c.det_threshold - C) / (c.det_noise * math.sqrt(2.0)))


@njit
def _bin(edges: np.ndarray, x: float) -> int:
    """The bin of x among edges (the first or last where x lies beyond them)."""
    j = 0
    while j + 2 < edges.shape[0] and x >= edges[j + 1]:
        j += 1
    return j


@njit
def calibrated_probability(c, side: float, C: float) -> float:
    """The share of markers of that apparent side [px] and contrast the detector found in
    the pattern's calibration (sec. 6.4)."""
    return c.det_found[_bin(c.det_sides, side), _bin(c.det_contrasts, C)]


@njit
def markers_hidden(c, s, sig, u: np.ndarray) -> np.ndarray:
    """Which markers of a fiducial pattern (sec. 6.3) the point model does not find in this
    frame, as a detector finds a marker: whole. A marker is found only with its four corners
    in view and none covered (the case's fixed occlusion), then with the probability the
    pattern's calibration gives its apparent side and contrast (at its first corner), or
    without one that of its contrast (sec. 6.1), one draw a marker (its first corner's)."""
    out = np.zeros(c.n_markers, np.bool_)
    drawn = u.shape[0] > 0
    for m in range(c.n_markers):
        i = 4 * m
        in_view, covered, side = True, False, 0.0
        for k in range(4):
            j, n = i + k, i + (k + 1) % 4
            in_view = in_view and sig.vis[j]
            covered = covered or s.occluded[j] == 1
            side += 0.25 * math.hypot(sig.uv[n, 0] - sig.uv[j, 0], sig.uv[n, 1] - sig.uv[j, 1])
        p = 1.0 - c.hide_p
        if c.det_calibrated:
            C = contrast(c, s.x, i) / c.det_contrast  # exp(-c r)
            p *= calibrated_probability(c, side, C)
        elif c.water_c > 0:
            p *= detection_probability(c, contrast(c, s.x, i))
        out[m] = not in_view or covered or (u[FRAME_FAIL + 1 + i] if drawn else 0.5) >= p
    return out


@njit
def detect(c, s, sig, noise: np.ndarray, u: np.ndarray, referenced: bool) -> int:
    """Which pattern points this frame detects (sig.vis), their noisy pixels (sig.uv) and
    weights (sig.weight); the count. Occlusion hides points; in attenuating water a point is
    detected with the probability of its contrast and its pixel noise grows as 1 / C. With
    referenced, only the points the reference image holds count (step 2's fit). A fiducial
    pattern's points are found or not a marker at a time (markers_hidden)."""
    P, uv, w = c.n_points, sig.uv, sig.vis
    water, drawn = c.water_c > 0, u.shape[0] > 0
    by_marker = markers_hidden(c, s, sig, u) if c.n_markers > 0 else np.zeros(0, np.bool_)
    n_vis = 0
    for i in range(P):
        gain = 1.0
        if c.n_markers > 0:
            hidden = by_marker[i // 4]
            if water and not c.det_calibrated:  # calibrated: the pixels' noise at any contrast
                gain = c.det_contrast / contrast(c, s.x, i)
        elif water:  # without draws (a test's frame), the likelier verdict
            C = contrast(c, s.x, i)
            kept = (1.0 - c.hide_p) * detection_probability(c, C)
            hidden = s.occluded[i] == 1 or (u[FRAME_FAIL + 1 + i] if drawn else 0.5) >= kept
            gain = c.det_contrast / C
        else:
            hidden = s.occluded[i] == 1 or (drawn and u[FRAME_FAIL + 1 + i] < c.hide_p)
        sig.weight[i] = 1.0 / (gain * gain)
        if referenced:
            w[i] = w[i] & s.ref_vis[i]
        if hidden:
            w[i] = False
        n_vis += w[i]
        if noise.shape[0]:
            uv[i, 0] += gain * noise[i, 0]
            uv[i, 1] += gain * noise[i, 1]
        if w[i] and drawn and u[POINT_OUTLIER + i] < c.point_outlier_p:
            angle = 2.0 * math.pi * u[POINT_OUTLIER + PMAX + i]
            uv[i, 0] += c.point_outlier_px * math.cos(angle)
            uv[i, 1] += c.point_outlier_px * math.sin(angle)
    return n_vis


@njit
def rendered(c, s, sig, h: np.ndarray, referenced: bool) -> int:
    """The pattern points the camera hook finds in this frame (sec. 6.4): it draws the frame
    from the true pose (it is the camera, the plant's side) and reads it with a real
    detector, into sig.uv and sig.vis; the count. With referenced, only the points the
    reference image holds count. A hook that fails ends the case as an error."""
    pose, found = np.empty(N_POSE), np.zeros(3 * PMAX)
    pose[0] = s.k * c.dt
    R = sig.R_true
    for i in range(3):
        pose[1 + i] = s.x[i]
        for j in range(3):
            pose[4 + 3 * i + j] = R[i, j]
        pose[13 + i] = sea.ground_velocity(c, s, R, i)
        pose[16 + i] = s.x[9 + i]
    status = camera_at(h[4])(pose.ctypes, found.ctypes)
    if status < 0:
        hook_failed(c, s, CAMERA_HOOK, status)
    n = 0
    for i in range(c.n_points):
        sig.uv[i, 0], sig.uv[i, 1] = found[2 * i], found[2 * i + 1]
        sig.vis[i] = found[2 * PMAX + i] > 0.5 and status >= 0
        if referenced:
            sig.vis[i] = sig.vis[i] & s.ref_vis[i]
        sig.weight[i] = 1.0
        n += sig.vis[i]
    return n
