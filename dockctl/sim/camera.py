"""Downward pinhole camera, platform pattern and homography-based visual error (model.md sec. 6).

The homography is fitted by the normalised DLT with G_33 = 1 as an 8-unknown least-squares
problem solved exactly through its normal equations, instead of a batched SVD of (N, 2P, 9):
exact with noise-free pixels and as accurate with noise. The Euclidean homography's middle
singular value comes from the closed-form eigenvalues of H^T H.

The per-point and per-entry arithmetic works on component rows with the case axis last:
image points (coordinate, P, N), weights (P, N), 3x3 matrices (3, 3, N). A pattern has a dozen
points and a 3x3 matrix nine entries, so with the case axis first numpy would loop over rows
that short; with it last every operation runs along the N cases. Sums over the points and
the small linear systems are batched matrix products, which want the case axis first; so do
the constants (CameraParams) and the cached reference side, as everywhere else.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

_COLLINEAR_TOL = 1e-9  # relative tolerance of the collinearity determinant


class CameraParams(NamedTuple):
    """Batched camera constants; P is the padded number of pattern points."""

    f: np.ndarray  # (N,) focal length [px]: K = [[f, 0, c_u], [0, f, c_v], [0, 0, 1]]
    centre: np.ndarray  # (N, 2) principal point (c_u, c_v) [px]
    size: np.ndarray  # (N, 2) width and height [px]
    points_n: np.ndarray  # (N, 3, P) pattern points in NED [m]
    points_valid: np.ndarray  # (N, P) False for padding
    features: np.ndarray  # (N, P, 5) plane_features of the pattern, platform-centred
    pixel_noise: np.ndarray  # (N,) [px]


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


def project(cam: CameraParams, R: np.ndarray, pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pixels (2, P, N) and visibility (P, N) of the pattern points seen from pose (R, pos).

    The camera frame is the body frame: X_c = R^T (X_n - pos). A point is visible when it is in
    front of the camera and inside the image.
    """
    X = np.matmul(R.transpose(0, 2, 1), cam.points_n - pos[:, :, None])
    X = np.ascontiguousarray(X.transpose(1, 2, 0))  # (3, P, N)
    in_front = X[2] > 1e-6
    f_z = cam.f / np.where(in_front, X[2], 1.0)
    uv = X[:2] * f_z + cam.centre.T[:, None, :]
    (u, v), (width, height) = uv, cam.size.T
    vis = in_front & (u >= 0) & (u <= width) & (v >= 0) & (v <= height) & cam.points_valid.T
    return uv, vis


def plane_features(pts: np.ndarray) -> np.ndarray:
    """(x, y, x^2, x y, y^2) of pattern points (N, P, 2) in the platform plane, (N, P, 5)."""
    x, y = pts[..., 0], pts[..., 1]
    return np.stack([x, y, x * x, x * y, y * y], axis=-1)


def _collinear(n: np.ndarray, m: np.ndarray, scale2: np.ndarray) -> np.ndarray:
    """True where a point set with count n and moments m = sums of plane_features is a line."""
    sx, sy, sxx, sxy, syy = (m[..., i] for i in range(5))
    det = (n * sxx - sx * sx) * (n * syy - sy * sy) - (n * sxy - sx * sy) ** 2
    return det <= _COLLINEAR_TOL * (n * n * scale2) ** 2


def general_position(features: np.ndarray, w: np.ndarray) -> np.ndarray:
    """True where the points with w = 1 contain 4 points no 3 of which are collinear, (N,).

    features are plane_features of the points. A planar set of 4 or more points has that
    property exactly when it is not contained in a line plus one point, so it suffices to test
    the whole set and each leave-one-out subset for collinearity.
    """
    n = w.sum(axis=1)
    m = np.matmul(w[:, None, :], features)[:, 0, :]
    scale2 = np.max(w * (features[..., 2] + features[..., 4]), axis=1) + 1e-300
    loo = m[:, None, :] - w[..., None] * features
    bad_loo = _collinear(n[:, None] - w, loo, scale2[:, None]) & (w > 0)
    return (n >= 4) & ~_collinear(n, m, scale2) & ~bad_loo.any(axis=1)


class Normalised(NamedTuple):
    """A Hartley-normalised point set: the DLT features of its points and its similarity."""

    F: np.ndarray  # (N, P, 6) (x^2, x y, y^2, x, y, 1) of the normalised points
    c: np.ndarray  # (2, N) weighted centroid [px]
    s: np.ndarray  # (N,) scale


def _count(w: np.ndarray) -> np.ndarray:
    return np.maximum(w.sum(axis=0), 1.0)


def _centred(m: np.ndarray, w: np.ndarray, n: np.ndarray):
    """Hartley normalisation of points m (2, P, N) with weights w (P, N) and their count n:
    the points about their weighted centroid c (2, N), d (2, P, N), their squared distances
    from it dd (P, N), c, and the scale s (N,) that makes their mean distance sqrt(2)."""
    c = (m * w).sum(axis=1) / n
    d = m - c[:, None, :]
    dd = d[0] * d[0] + d[1] * d[1]
    mean = (w * np.sqrt(dd)).sum(axis=0) / n
    return d, dd, c, np.sqrt(2.0) / np.maximum(mean, 1e-12)


def normalise(m: np.ndarray, w: np.ndarray) -> Normalised:
    """The normalised reference side of the DLT for pixels m (2, P, N) weighted by w (P, N).

    It depends only on the reference image and the weights, so a caller may keep it for as
    long as the set of matched points does not change.
    """
    d, _, c, s = _centred(m, w, _count(w))
    x, y = d * s
    F = np.stack([x * x, x * y, y * y, x, y, np.ones_like(x)], axis=2)  # (P, N, 6)
    return Normalised(np.ascontiguousarray(F.transpose(1, 0, 2)), c, s)


def _inv_sym3(a, b, c, d, e, f) -> tuple[np.ndarray, ...]:
    """The entries (a, b, c, d, e, f) of the inverse of symmetric 3x3 matrices with entries
    [[a, b, c], [b, d, e], [c, e, f]], by cofactors."""
    A, B, C = d * f - e * e, c * e - b * f, b * e - c * d
    D, E, F = a * f - c * c, b * c - a * e, a * d - b * b
    inv_det = 1.0 / (a * A + b * B + c * C)
    return A * inv_det, B * inv_det, C * inv_det, D * inv_det, E * inv_det, F * inv_det


# Where S, [B1 | B2 | b1 | b2], Q and d sit in the flattened (4 x 6) moments of fit_homography:
# row 0 weights 1, rows 1-3 weight x', y', x'^2 + y'^2; columns x^2, xy, y^2, x, y, 1. For S
# and Q their distinct entries (a, b, c, d, e, f as in _inv_sym3).
_S = np.array([0, 1, 3, 2, 4, 5])
_S_DIAG = (0, 3, 5)  # a, d, f: the diagonal among (a, b, c, d, e, f)
_SYM = np.array([0, 1, 2, 1, 3, 4, 2, 4, 5])  # the 3x3 matrix from (a, b, c, d, e, f)
_B = np.array([[6, 7, 12, 13, 9, 15], [7, 8, 13, 14, 10, 16], [9, 10, 15, 16, 11, 17]])
_Q = np.array([18, 19, 20])
_D = np.array([21, 22])  # d


class Homography(NamedTuple):
    """A homography fitted between normalised point sets: m_c ~ T_c^-1 Gn T_r m_r, with the
    similarities T = [[s, 0, -s c_0], [0, s, -s c_1], [0, 0, 1]] of the two normalisations."""

    Gn: np.ndarray  # (3, 3, N)
    c_r: np.ndarray  # (2, N)
    s_r: np.ndarray  # (N,)
    c_c: np.ndarray  # (2, N)
    s_c: np.ndarray  # (N,)


def fit_homography(ref: Normalised, m_c: np.ndarray, w: np.ndarray, ok: np.ndarray) -> Homography:
    """The homography m_c ~ G m_r from weighted pixel correspondences m (2, P, N), w (P, N).

    ref is `normalise(m_r, w)`. Normalised DLT with G_33 = 1. With p = (x, y, 1), q = (x, y)
    in the normalised reference image and (x', y') in the normalised current one, the normal
    equations of the unknowns (g1, g2, c) (the rows of G and its last row's first two entries)
    are
        [[S, 0, -B1], [0, S, -B2], [-B1^T, -B2^T, Q]] (g1, g2, c) = (b1, b2, -d),
    S = sum p p^T, B1 = sum x' p q^T, Q = sum (x'^2 + y'^2) q q^T, b1 = sum x' p,
    d = sum (x'^2 + y'^2) q, solved exactly through S^-1 and the 2x2 Schur complement.
    Cases with ok False get some finite homography.
    """
    off, off2, c_c, s_c = _centred(m_c, w, _count(w))
    P, N = w.shape
    V = np.empty((4, P, N))  # weights w (1, x', y', x'^2 + y'^2)
    V[0] = w
    sw = s_c * w
    np.multiply(off, sw, out=V[1:3])
    np.multiply(off2, s_c * sw, out=V[3])
    # the sums over the points, and the small systems below, as batched matrix products with
    # the case axis first: one product each instead of a dozen operations on rows
    mom = np.matmul(np.ascontiguousarray(V.transpose(2, 0, 1)), ref.F).reshape(N, 24)
    S = list(mom.T[_S])
    fail = None if ok.all() else ~ok
    if fail is not None:  # S = I
        S = [np.where(fail, float(i in _S_DIAG), v) for i, v in enumerate(S)]
    Si = np.array(_inv_sym3(*S))[_SYM].T.reshape(N, 3, 3)
    Bb = mom.take(_B, axis=1)  # (N, 3, 6) = [B1 | B2 | b1 | b2]
    Y = np.matmul(Si, Bb)
    Z = np.matmul(np.ascontiguousarray(Bb[:, :, :4].transpose(0, 2, 1)), Y)  # (N, 4, 6)
    q00, q01, q11 = mom.T[_Q]
    A00, A01 = q00 - Z[:, 0, 0] - Z[:, 2, 2], q01 - Z[:, 0, 1] - Z[:, 2, 3]
    A10, A11 = q01 - Z[:, 1, 0] - Z[:, 3, 2], q11 - Z[:, 1, 1] - Z[:, 3, 3]
    d0, d1 = mom.T[_D]
    r0, r1 = Z[:, 0, 4] + Z[:, 2, 5] - d0, Z[:, 1, 4] + Z[:, 3, 5] - d1
    if fail is not None:  # A = I
        A00, A11 = np.where(fail, 1.0, A00), np.where(fail, 1.0, A11)
        A01, A10 = np.where(fail, 0.0, A01), np.where(fail, 0.0, A10)
    det = A00 * A11 - A01 * A10
    c0 = (A11 * r0 - A01 * r1) / det
    c1 = (A00 * r1 - A10 * r0) / det
    Y = np.ascontiguousarray(Y.transpose(1, 2, 0))  # (3, 6, N)
    Gn = np.empty((3, 3, N))
    Gn[0] = Y[:, 4] + Y[:, 0] * c0 + Y[:, 1] * c1
    Gn[1] = Y[:, 5] + Y[:, 2] * c0 + Y[:, 3] * c1
    Gn[2, 0], Gn[2, 1], Gn[2, 2] = c0, c1, 1.0
    return Homography(Gn, ref.c, ref.s, c_c, s_c)


def reprojection_rms(h: Homography, ref: Normalised, m_c: np.ndarray, w: np.ndarray) -> np.ndarray:
    """RMS distance [px] between m_c and the reference points mapped by the fit, over w, (N,).

    Measured between the normalised sets and scaled back by the current image's 1 / s_c.
    """
    q = (m_c - h.c_c[:, None, :]) * h.s_c
    p = ref.F[:, :, 3:].transpose(2, 1, 0)  # (x, y, 1) of the normalised reference, (3, P, N)
    mapped = [h.Gn[i, 0] * p[0] + h.Gn[i, 1] * p[1] + h.Gn[i, 2] for i in range(3)]  # Gn p
    du, dv = mapped[0] / mapped[2] - q[0], mapped[1] / mapped[2] - q[1]
    return np.sqrt((w * (du * du + dv * dv)).sum(axis=0) / _count(w)) / h.s_c


def conjugate(
    alpha: np.ndarray, a: np.ndarray, G: np.ndarray, beta: np.ndarray, b: np.ndarray
) -> np.ndarray:
    """L G R (3, 3, N) for L = [[alpha, 0, a_0], [0, alpha, a_1], [0, 0, 1]] and R likewise
    (beta, b), with a and b (2, N)."""
    LG = np.empty_like(G)
    LG[:2] = alpha * G[:2] + a[:, None, :] * G[2]
    LG[2] = G[2]
    H = np.empty_like(G)
    H[:, :2] = beta * LG[:, :2]
    H[:, 2] = b[0] * LG[:, 0] + b[1] * LG[:, 1] + LG[:, 2]
    return H


_AI, _AJ = np.array([0, 1, 2, 0, 0, 1]), np.array([0, 1, 2, 1, 2, 2])  # entries a..f of H^T H


def middle_singular_value(H: np.ndarray) -> np.ndarray:
    """sigma_2 of H (3, 3, N) from the closed-form eigenvalues of the symmetric A = H^T H."""
    a, b, c, d, e, f = (H[:, _AI] * H[:, _AJ]).sum(axis=0)  # (H^T H)_ij = sum_k H_ki H_kj
    q = (a + b + c) / 3.0
    a, b, c = a - q, b - q, c - q  # A - q I
    p = np.sqrt((a * a + b * b + c * c + 2.0 * (d * d + e * e + f * f)) / 6.0)
    spread = p > 1e-12 * q  # otherwise all three eigenvalues equal q
    ps = np.where(spread, p, 1.0)
    det = a * (b * c - f * f) - d * (d * c - f * e) + e * (d * f - b * e)
    ang = np.arccos(np.clip(0.5 * det / (ps * ps * ps), -1.0, 1.0)) / 3.0
    lam1 = q + 2.0 * ps * np.cos(ang)
    lam3 = q + 2.0 * ps * np.cos(ang + 2.0 * np.pi / 3.0)
    lam2 = np.where(spread, 3.0 * q - lam1 - lam3, q)
    return np.sqrt(np.maximum(lam2, 0.0))


def euclidean_homography(h: Homography, cam: CameraParams) -> np.ndarray:
    """H = K^-1 G K (3, 3, N) scaled to unit middle singular value, with positive depth of
    the centre.

    K^-1 is a similarity too, so the normalisations of the calibrated points follow from
    those of the pixels (scale s f, centroid (c - centre) / f): H = T'_c^-1 Gn T'_r directly.
    """
    f, centre = cam.f, cam.centre.T
    c_c, c_r = (h.c_c - centre) / f, h.c_r - centre
    H = conjugate(1.0 / (f * h.s_c), c_c, h.Gn, f * h.s_r, -h.s_r * c_r)
    s = middle_singular_value(H) * np.where(H[2, 2] < 0, -1.0, 1.0)
    return H / s


def visual_error(H: np.ndarray, Z_r: np.ndarray) -> np.ndarray:
    """e = (I - H) P_r with P_r = (0, 0, Z_r), (N, 3), for H (3, 3, N)."""
    e = -Z_r * H[:, 2]
    e[2] += Z_r
    return e.T
