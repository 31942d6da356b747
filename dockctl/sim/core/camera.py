"""Downward pinhole camera, platform pattern and homography-based visual error (model.md sec. 6).

One frame: project the pattern into the image (`project`), keep the points seen in both the
reference and the current image, check that they hold 4 points in general position
(`general_position`), fit the pixel homography G by the normalised DLT (`fit_homography`),
turn it into the Euclidean homography H = K^-1 G K (`euclidean_homography`) and read
e = (I - H) P_r off it (`visual_error`). Which points a frame detects, in water that attenuates
their contrast (sec. 6.1), is core.detection's; the robust fit (sec. 6.2, `consensus`) keeps the
largest set of points one homography maps within the inlier distance. c is the case's
constants record.
"""

from __future__ import annotations

import math

import numpy as np

from dockctl.sim.core.detection import detect, rendered
from dockctl.sim.core.jit import njit
from dockctl.sim.core.layout import FRAME_FAIL

COLLINEAR_TOL = 1e-9  # relative tolerance of the collinearity determinant
IN_FRONT = 1e-6  # a point is in front of the camera beyond this depth [m]
RANSAC_MAX_TRIALS = 64  # minimal samples the robust fit draws at most
RANSAC_CONFIDENCE = 0.999  # it stops once a sample of inliers only is this likely drawn
MINSTD_A, MINSTD_M = 48271, 2147483647  # the sampler's generator (Park and Miller's minimal)


@njit
def project(c, R: np.ndarray, pos: np.ndarray, uv: np.ndarray, vis: np.ndarray) -> None:
    """Pixels uv (P, 2) and visibility vis (P,) of the pattern seen from pose (R, pos).

    The camera frame is the body frame: X_c = R^T (X_n - pos). A point is visible when it is in
    front of the camera and inside the image.
    """
    for i in range(c.n_points):
        d0 = c.pattern[i, 0] + c.platform[0] - pos[0]
        d1 = c.pattern[i, 1] + c.platform[1] - pos[1]
        d2 = c.platform[2] - pos[2]
        X = R[0, 0] * d0 + R[1, 0] * d1 + R[2, 0] * d2
        Y = R[0, 1] * d0 + R[1, 1] * d1 + R[2, 1] * d2
        Z = R[0, 2] * d0 + R[1, 2] * d1 + R[2, 2] * d2
        in_front = Z > IN_FRONT
        f_z = c.f / Z if in_front else c.f
        u, v = X * f_z + c.centre[0], Y * f_z + c.centre[1]
        uv[i, 0], uv[i, 1] = u, v
        vis[i] = in_front and 0.0 <= u <= c.size[0] and 0.0 <= v <= c.size[1]


@njit
def _collinear(n: float, sx, sy, sxx, sxy, syy, scale2: float) -> bool:
    """True where a point set of count n and moments (sums of x, y, x^2, x y, y^2) is a line."""
    det = (n * sxx - sx * sx) * (n * syy - sy * sy) - (n * sxy - sx * sy) ** 2
    return det <= COLLINEAR_TOL * (n * n * scale2) ** 2


@njit
def general_position(c, w: np.ndarray) -> bool:
    """True when the pattern points with w hold 4 points no 3 of which are collinear.

    A planar set of 4 or more points has that property exactly when it is not contained in a
    line plus one point, so it suffices to test the whole set and each leave-one-out subset.
    """
    n = sx = sy = sxx = sxy = syy = scale2 = 0.0
    for i in range(c.n_points):
        if w[i]:
            x, y = c.pattern[i, 0], c.pattern[i, 1]
            n += 1.0
            sx, sy, sxx, sxy, syy = sx + x, sy + y, sxx + x * x, sxy + x * y, syy + y * y
            scale2 = max(scale2, x * x + y * y)
    scale2 += 1e-300
    if n < 4 or _collinear(n, sx, sy, sxx, sxy, syy, scale2):
        return False
    for i in range(c.n_points):
        if w[i]:
            x, y = c.pattern[i, 0], c.pattern[i, 1]
            if _collinear(n - 1, sx - x, sy - y, sxx - x * x, sxy - x * y, syy - y * y, scale2):
                return False
    return True


@njit
def normalisation(m: np.ndarray, w: np.ndarray, P: int) -> tuple[float, float, float]:
    """Hartley normalisation (c_0, c_1, s) of the points m (P, 2) with w: their centroid and
    the scale that makes their mean distance from it sqrt(2)."""
    n = c0 = c1 = 0.0
    for i in range(P):
        if w[i]:
            n += 1.0
            c0 += m[i, 0]
            c1 += m[i, 1]
    n = max(n, 1.0)
    c0, c1 = c0 / n, c1 / n
    mean = 0.0
    for i in range(P):
        if w[i]:
            mean += math.sqrt((m[i, 0] - c0) ** 2 + (m[i, 1] - c1) ** 2)
    return c0, c1, math.sqrt(2.0) / max(mean / n, 1e-12)


@njit
def _solve_spd(A: np.ndarray, b: np.ndarray) -> None:
    """b = A^-1 b for a symmetric positive definite A, by Cholesky (A is overwritten)."""
    n = b.shape[0]
    for j in range(n):
        d = A[j, j]
        for k in range(j):
            d -= A[j, k] * A[j, k]
        d = math.sqrt(d)
        A[j, j] = d
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s -= A[i, k] * A[j, k]
            A[i, j] = s / d
    for i in range(n):  # L y = b
        s = b[i]
        for k in range(i):
            s -= A[i, k] * b[k]
        b[i] = s / A[i, i]
    for i in range(n - 1, -1, -1):  # L^T x = y
        s = b[i]
        for k in range(i + 1, n):
            s -= A[k, i] * b[k]
        b[i] = s / A[i, i]


@njit
def fit_homography(
    ref: np.ndarray, cur: np.ndarray, w: np.ndarray, wt: np.ndarray, P: int, Tr: tuple, Tc: tuple
) -> np.ndarray:
    """Gn (3, 3), the homography between the normalised point sets: cur ~ G ref with
    G = T_c^-1 Gn T_r, T = [[s, 0, -s c_0], [0, s, -s c_1], [0, 0, 1]] for T = (c_0, c_1, s).

    Normalised DLT with Gn_33 = 1: each correspondence p = (x, y, 1) -> (x', y') gives the rows
    [p, 0, -x' (x, y)] and [0, p, -y' (x, y)] of a linear least-squares problem in the other
    eight entries, solved through its normal equations, each point's rows weighted by wt
    (the inverse of its noise variance, relative). Only the lower triangle of the normal
    matrix is formed: the Cholesky solve reads no other.
    """
    A = np.zeros((8, 8))
    b = np.zeros(8)
    row = np.zeros(8)
    for i in range(P):
        if not w[i]:
            continue
        x, y = Tr[2] * (ref[i, 0] - Tr[0]), Tr[2] * (ref[i, 1] - Tr[1])
        X, Y = Tc[2] * (cur[i, 0] - Tc[0]), Tc[2] * (cur[i, 1] - Tc[1])
        sw = math.sqrt(wt[i])
        for target, off in ((X, 0), (Y, 3)):
            row[:] = 0.0
            row[off], row[off + 1], row[off + 2] = sw * x, sw * y, sw
            row[6], row[7] = -target * x * sw, -target * y * sw
            t = sw * target
            for j in range(8):
                b[j] += row[j] * t
                for k in range(j + 1):
                    A[j, k] += row[j] * row[k]
    _solve_spd(A, b)
    Gn = np.empty((3, 3))
    Gn[0, 0], Gn[0, 1], Gn[0, 2] = b[0], b[1], b[2]
    Gn[1, 0], Gn[1, 1], Gn[1, 2] = b[3], b[4], b[5]
    Gn[2, 0], Gn[2, 1], Gn[2, 2] = b[6], b[7], 1.0
    return Gn


@njit
def reprojection_rms(
    Gn: np.ndarray, ref: np.ndarray, cur: np.ndarray, w: np.ndarray, P: int, Tr, Tc
) -> float:
    """RMS distance [px] between the current points and the reference points mapped by the
    fit, measured between the normalised sets and scaled back by the current image's 1 / s."""
    n = acc = 0.0
    for i in range(P):
        if w[i]:
            X, Y = Tc[2] * (cur[i, 0] - Tc[0]), Tc[2] * (cur[i, 1] - Tc[1])
            p0, p1 = mapped(Gn, ref, i, Tr)
            acc += (p0 - X) ** 2 + (p1 - Y) ** 2
            n += 1.0
    return math.sqrt(acc / max(n, 1.0)) / Tc[2]


@njit
def mapped(Gn: np.ndarray, ref: np.ndarray, i: int, Tr) -> tuple[float, float]:
    """Reference point i mapped by the fit Gn, both in normalised coordinates."""
    x, y = Tr[2] * (ref[i, 0] - Tr[0]), Tr[2] * (ref[i, 1] - Tr[1])
    m0 = Gn[0, 0] * x + Gn[0, 1] * y + Gn[0, 2]
    m1 = Gn[1, 0] * x + Gn[1, 1] * y + Gn[1, 2]
    m2 = Gn[2, 0] * x + Gn[2, 1] * y + Gn[2, 2]
    return m0 / m2, m1 / m2


@njit
def middle_singular_value(H: np.ndarray) -> float:
    """sigma_2 of H (3, 3) from the closed-form eigenvalues of the symmetric A = H^T H."""
    a = H[0, 0] ** 2 + H[1, 0] ** 2 + H[2, 0] ** 2
    b = H[0, 1] ** 2 + H[1, 1] ** 2 + H[2, 1] ** 2
    cc = H[0, 2] ** 2 + H[1, 2] ** 2 + H[2, 2] ** 2
    d = H[0, 0] * H[0, 1] + H[1, 0] * H[1, 1] + H[2, 0] * H[2, 1]
    e = H[0, 0] * H[0, 2] + H[1, 0] * H[1, 2] + H[2, 0] * H[2, 2]
    f = H[0, 1] * H[0, 2] + H[1, 1] * H[1, 2] + H[2, 1] * H[2, 2]
    q = (a + b + cc) / 3.0
    a, b, cc = a - q, b - q, cc - q  # A - q I
    p = math.sqrt((a * a + b * b + cc * cc + 2.0 * (d * d + e * e + f * f)) / 6.0)
    if not p > 1e-12 * q:  # all three eigenvalues equal q
        return math.sqrt(max(q, 0.0))
    det = a * (b * cc - f * f) - d * (d * cc - f * e) + e * (d * f - b * e)
    ang = math.acos(min(max(0.5 * det / (p * p * p), -1.0), 1.0)) / 3.0
    lam1 = q + 2.0 * p * math.cos(ang)
    lam3 = q + 2.0 * p * math.cos(ang + 2.0 * math.pi / 3.0)
    return math.sqrt(max(3.0 * q - lam1 - lam3, 0.0))


@njit
def euclidean_homography(c, Gn: np.ndarray, Tr: tuple, Tc: tuple) -> np.ndarray:
    """H = K^-1 G K (3, 3) with G = T_c^-1 Gn T_r, scaled to unit middle singular value, with
    the sign that gives the platform centre positive depth."""
    f, cu, cv = c.f, c.centre[0], c.centre[1]
    L = np.array(  # K^-1 T_c^-1
        [
            [1.0 / (f * Tc[2]), 0.0, (Tc[0] - cu) / f],
            [0.0, 1.0 / (f * Tc[2]), (Tc[1] - cv) / f],
            [0.0, 0.0, 1.0],
        ]
    )
    R = np.array(  # T_r K
        [
            [Tr[2] * f, 0.0, Tr[2] * (cu - Tr[0])],
            [0.0, Tr[2] * f, Tr[2] * (cv - Tr[1])],
            [0.0, 0.0, 1.0],
        ]
    )
    H = _matmul3(_matmul3(L, Gn), R)
    s = middle_singular_value(H)
    if H[2, 2] < 0:
        s = -s
    for i in range(3):
        for j in range(3):
            H[i, j] /= s
    return H


@njit
def _matmul3(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]
    return out


@njit
def visual_error(H: np.ndarray, Z_r: float, e: np.ndarray) -> None:
    """e = (I - H) P_r with P_r = (0, 0, Z_r)."""
    e[0] = -Z_r * H[0, 2]
    e[1] = -Z_r * H[1, 2]
    e[2] = Z_r - Z_r * H[2, 2]


@njit
def transfer_error(Gn: np.ndarray, ref: np.ndarray, cur: np.ndarray, i: int, Tr, Tc) -> float:
    """Distance [px] between current point i and its reference point mapped by the fit."""
    p0, p1 = mapped(Gn, ref, i, Tr)
    return math.hypot(p0 / Tc[2] + Tc[0] - cur[i, 0], p1 / Tc[2] + Tc[1] - cur[i, 1])


@njit
def inliers(c, s, sig, fit: np.ndarray, among: np.ndarray, out: np.ndarray) -> int:
    """Fit to the points with fit, then mark in out (and count) those among `among` that the
    fit maps within inlier_px, each distance scaled by its point's noise (sec. 6.2)."""
    P, uv = c.n_points, sig.uv
    Tr, Tc = normalisation(s.ref_uv, fit, P), normalisation(uv, fit, P)
    Gn = fit_homography(s.ref_uv, uv, fit, sig.weight, P, Tr, Tc)
    n = 0
    for i in range(P):
        d = transfer_error(Gn, s.ref_uv, uv, i, Tr, Tc) if among[i] else math.inf
        out[i] = d * math.sqrt(sig.weight[i]) < c.inlier_px
        n += out[i]
    return n


@njit
def consensus(c, s, sig, w: np.ndarray, u0: float) -> bool:
    """The robust fit (sec. 6.2): w becomes the largest set of detected points that a
    homography fitted to four of them maps within inlier_px (RANSAC over minimal samples
    drawn by a generator seeded from u0, the frame's draw), refitted to its own inliers.
    False when no such set holds half the points and four in general position: the frame
    cannot estimate e. Sets sig.n_rejected."""
    P = c.n_points
    idx = np.empty(P, np.int64)
    n = 0
    for i in range(P):
        if w[i]:
            idx[n] = i
            n += 1
    best, trial, sample = np.zeros(P, np.bool_), np.zeros(P, np.bool_), np.zeros(P, np.bool_)
    best_n = inliers(c, s, sig, w, w, best) if general_position(c, w) else 0
    state = 1 + int(u0 * (MINSTD_M - 2))
    needed, k = 0 if best_n == n else RANSAC_MAX_TRIALS, 0
    while k < needed:
        k += 1
        sample[:] = False
        picked = 0
        while picked < 4:
            state = state * MINSTD_A % MINSTD_M
            j = idx[state % n]
            picked += not sample[j]
            sample[j] = True
        if not general_position(c, sample):
            continue
        m = inliers(c, s, sig, sample, w, trial)
        if m > best_n and general_position(c, trial):
            m = inliers(c, s, sig, trial, w, trial)  # refitted to its inliers
            if m > best_n and general_position(c, trial):
                best_n = m
                best[:] = trial
                miss = 1.0 - (best_n / n) ** 4  # a sample holds an outlier
                if miss <= 0.0:
                    break
                more = math.log(1.0 - RANSAC_CONFIDENCE) / math.log(miss)
                needed = min(needed, int(math.ceil(more)))
    sig.n_rejected = n - best_n
    if best_n < 4 or 2 * best_n < n:
        return False
    for i in range(P):
        w[i] = best[i]
    return True


@njit
def sees(c, s, sig, u: np.ndarray, h: np.ndarray) -> bool:
    """Whether a frame detects the pattern well enough to fit it, as frame() would (the frame
    not lost, the points in view, in the water and not hidden, in general position), without
    the fit: step 1's "target seen" (sec. 7), before any reference image."""
    if u.shape[0] and u[FRAME_FAIL] < c.frame_loss:
        return False
    if c.cam_rendered:
        rendered(c, s, sig, h, False)
        return general_position(c, sig.vis)
    project(c, sig.R_true, s.x[:3], sig.uv, sig.vis)
    if u.shape[0] or c.water_c > 0.0 or c.occlusion_fraction > 0.0:  # else it hides nothing
        detect(c, s, sig, sig.uv[:0], u, False)  # no pixel noise: visibility alone
    return general_position(c, sig.vis)


@njit
def frame(c, s, sig, noise: np.ndarray, u: np.ndarray, with_residual: bool, h) -> bool:
    """One camera frame from the true pose: True when the target is seen, and then the
    measured visual error in s.e. noise (P, 2) is this frame's pixel noise [px] (or empty),
    u this step's failure draws (a lost frame, hidden points, outliers; empty without any).

    Sets sig.n_vis (the points used), sig.n_rejected and, with with_residual, sig.residual
    (all only ever recorded).
    """
    P = c.n_points
    uv, w = sig.uv, sig.vis
    sig.n_rejected = 0.0
    if u.shape[0] and u[FRAME_FAIL] < c.frame_loss:
        sig.n_vis = 0
        return False
    if c.cam_rendered:
        sig.n_vis = rendered(c, s, sig, h, True)
    else:
        project(c, sig.R_true, s.x[:3], uv, w)
        sig.n_vis = detect(c, s, sig, noise, u, True)
    if c.ransac and sig.n_vis >= 4:
        if not consensus(c, s, sig, w, u[FRAME_FAIL] if u.shape[0] else 0.5):
            return False
        sig.n_vis -= sig.n_rejected
    if not general_position(c, w):
        return False
    Tr, Tc = normalisation(s.ref_uv, w, P), normalisation(uv, w, P)
    Gn = fit_homography(s.ref_uv, uv, w, sig.weight, P, Tr, Tc)
    visual_error(euclidean_homography(c, Gn, Tr, Tc), c.Z_r, s.e)
    if with_residual:
        sig.residual = reprojection_rms(Gn, s.ref_uv, uv, w, P, Tr, Tc)
    return True
