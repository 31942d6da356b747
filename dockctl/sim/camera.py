"""Downward pinhole camera, platform pattern and homography-based visual error (model.md sec. 6).

The homography is fitted by the normalised DLT with G_33 = 1 as an 8-unknown least-squares
problem solved exactly through its normal equations, instead of a batched SVD of (N, 2P, 9):
exact with noise-free pixels and as accurate with noise. The Euclidean homography's middle
singular value comes from the closed-form eigenvalues of H^T H.

Point sets are laid out (N, coordinate, P): each coordinate of all of a case's points is
contiguous, which keeps the per-point arithmetic on long, unit-stride rows.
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
    """Pixels (N, 2, P) and visibility (N, P) of the pattern points seen from pose (R, pos).

    The camera frame is the body frame: X_c = R^T (X_n - pos). A point is visible when it is in
    front of the camera and inside the image.
    """
    X = np.matmul(R.transpose(0, 2, 1), cam.points_n - pos[:, :, None])
    Z = X[:, 2]
    in_front = Z > 1e-6
    f_z = cam.f[:, None] / np.where(in_front, Z, 1.0)
    uv = X[:, :2] * f_z[:, None, :] + cam.centre[:, :, None]
    inside = ((uv >= 0) & (uv <= cam.size[:, :, None])).all(axis=1)
    return uv, in_front & inside & cam.points_valid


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
    c: np.ndarray  # (N, 2) weighted centroid [px]
    s: np.ndarray  # (N,) scale


def _normalise(m: np.ndarray, w: np.ndarray, n: np.ndarray):
    """Hartley normalisation of points m (N, 2, P): weighted centroid c (N, 2) to the origin,
    mean distance sqrt(2). Returns the normalised points (N, 2, P), c and the scale s (N,)."""
    c = np.matmul(m, w[:, :, None])[:, :, 0] / n[:, None]
    d = m - c[:, :, None]
    mean = np.sum(w * np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1]), axis=1) / n
    s = np.sqrt(2.0) / np.maximum(mean, 1e-12)
    return d * s[:, None, None], c, s


def _count(w: np.ndarray) -> np.ndarray:
    return np.maximum(w.sum(axis=1), 1.0)


def normalise(m: np.ndarray, w: np.ndarray) -> Normalised:
    """The normalised reference side of the DLT for pixels m (N, 2, P) weighted by w (N, P).

    It depends only on the reference image and the weights, so a caller may keep it for as
    long as the set of matched points does not change.
    """
    q, c, s = _normalise(m, w, _count(w))
    x, y = q[:, 0], q[:, 1]
    return Normalised(np.stack([x * x, x * y, y * y, x, y, np.ones_like(x)], axis=2), c, s)


def _inv_sym3(S: np.ndarray) -> np.ndarray:
    """Inverse of symmetric 3x3 matrices (N, 3, 3) by cofactors."""
    a, b, c = S[:, 0, 0], S[:, 0, 1], S[:, 0, 2]
    d, e, f = S[:, 1, 1], S[:, 1, 2], S[:, 2, 2]
    A, B, C = d * f - e * e, c * e - b * f, b * e - c * d
    D, E, F = a * f - c * c, b * c - a * e, a * d - b * b
    inv_det = 1.0 / (a * A + b * B + c * C)
    return np.stack([A, B, C, B, D, E, C, E, F], axis=1).reshape(-1, 3, 3) * inv_det[:, None, None]


# Where S, [B1 | B2 | b1 | b2] and Q sit in the flattened (4 x 6) moments of fit_homography:
# row 0 weights 1, rows 1-3 weight x', y', x'^2 + y'^2; columns x^2, xy, y^2, x, y, 1.
_S = np.array([[0, 1, 3], [1, 2, 4], [3, 4, 5]])
_B = np.array([[6, 7, 12, 13, 9, 15], [7, 8, 13, 14, 10, 16], [9, 10, 15, 16, 11, 17]])
_Q = np.array([[18, 19], [19, 20]])


class Homography(NamedTuple):
    """A homography fitted between normalised point sets: m_c ~ T_c^-1 Gn T_r m_r, with the
    similarities T = [[s, 0, -s c_0], [0, s, -s c_1], [0, 0, 1]] of the two normalisations."""

    Gn: np.ndarray  # (N, 3, 3)
    c_r: np.ndarray  # (N, 2)
    s_r: np.ndarray  # (N,)
    c_c: np.ndarray  # (N, 2)
    s_c: np.ndarray  # (N,)


def fit_homography(ref: Normalised, m_c: np.ndarray, w: np.ndarray, ok: np.ndarray) -> Homography:
    """The homography m_c ~ G m_r from weighted pixel correspondences (N, 2, P).

    ref is `normalise(m_r, w)`. Normalised DLT with G_33 = 1. With p = (x, y, 1), q = (x, y)
    in the normalised reference image and (x', y') in the normalised current one, the normal
    equations of the unknowns (g1, g2, c) (the rows of G and its last row's first two entries)
    are
        [[S, 0, -B1], [0, S, -B2], [-B1^T, -B2^T, Q]] (g1, g2, c) = (b1, b2, -d),
    S = sum p p^T, B1 = sum x' p q^T, Q = sum (x'^2 + y'^2) q q^T, b1 = sum x' p,
    d = sum (x'^2 + y'^2) q, solved exactly through S^-1 and the 2x2 Schur complement.
    Cases with ok False get some finite homography.
    """
    q, c_c, s_c = _normalise(m_c, w, _count(w))
    V = np.empty((len(ok), 4, w.shape[1]))  # weights w (1, x', y', x'^2 + y'^2)
    V[:, 0] = w
    V[:, 1:3] = q * w[:, None, :]
    V[:, 3] = w * (q[:, 0] * q[:, 0] + q[:, 1] * q[:, 1])
    mom = np.matmul(V, ref.F).reshape(-1, 24)  # sums of {1, x', y', r} x {x^2, xy, y^2, x, y, 1}
    S = mom.take(_S, axis=1)
    fail = None if ok.all() else ~ok
    if fail is not None:
        S[fail] = np.eye(3)
    Bb = mom.take(_B, axis=1)  # (N, 3, 6) = [B1 | B2 | b1 | b2]
    Y = np.matmul(_inv_sym3(S), Bb)
    Z = np.matmul(Bb[:, :, :4].transpose(0, 2, 1), Y)  # (N, 4, 6)
    A = mom.take(_Q, axis=1) - Z[:, 0:2, 0:2] - Z[:, 2:4, 2:4]
    r = Z[:, 0:2, 4] + Z[:, 2:4, 5] - mom[:, 21:23]
    if fail is not None:
        A[fail] = np.eye(2)
    det = A[:, 0, 0] * A[:, 1, 1] - A[:, 0, 1] * A[:, 1, 0]
    c0 = (A[:, 1, 1] * r[:, 0] - A[:, 0, 1] * r[:, 1]) / det
    c1 = (A[:, 0, 0] * r[:, 1] - A[:, 1, 0] * r[:, 0]) / det
    Gn = np.empty((len(ok), 3, 3))
    Gn[:, :2, :] = (Y[:, :, 4:6] + Y[:, :, 0:4:2] * c0[:, None, None]).transpose(0, 2, 1)
    Gn[:, :2, :] += (Y[:, :, 1:4:2] * c1[:, None, None]).transpose(0, 2, 1)
    Gn[:, 2, 0], Gn[:, 2, 1], Gn[:, 2, 2] = c0, c1, 1.0
    return Homography(Gn, ref.c, ref.s, c_c, s_c)


def reprojection_rms(h: Homography, ref: Normalised, m_c: np.ndarray, w: np.ndarray) -> np.ndarray:
    """RMS distance [px] between m_c and the reference points mapped by the fit, over w, (N,).

    Measured between the normalised sets and scaled back by the current image's 1 / s_c.
    """
    q = (m_c - h.c_c[:, :, None]) * h.s_c[:, None, None]
    mapped = np.matmul(h.Gn, ref.F[:, :, 3:].transpose(0, 2, 1))  # Gn (x, y, 1)
    err = mapped[:, :2] / mapped[:, 2:] - q
    return np.sqrt(np.sum(w * (err[:, 0] ** 2 + err[:, 1] ** 2), axis=1) / _count(w)) / h.s_c


def conjugate(
    alpha: np.ndarray, a: np.ndarray, G: np.ndarray, beta: np.ndarray, b: np.ndarray
) -> np.ndarray:
    """L G R for L = [[alpha, 0, a_0], [0, alpha, a_1], [0, 0, 1]] and R likewise (beta, b)."""
    L, R = np.zeros_like(G), np.zeros_like(G)
    L[:, 0, 0], L[:, 1, 1], L[:, :2, 2], L[:, 2, 2] = alpha, alpha, a, 1.0
    R[:, 0, 0], R[:, 1, 1], R[:, :2, 2], R[:, 2, 2] = beta, beta, b, 1.0
    return L @ G @ R


def middle_singular_value(H: np.ndarray) -> np.ndarray:
    """sigma_2 of H (N, 3, 3) from the closed-form eigenvalues of the symmetric A = H^T H."""
    A = np.matmul(H.transpose(0, 2, 1), H).reshape(-1, 9)
    a, d, e, _, b, f, _, _, c = np.ascontiguousarray(A.T)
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
    """H = K^-1 G K scaled to unit middle singular value, with positive depth of the centre.

    K^-1 is a similarity too, so the normalisations of the calibrated points follow from
    those of the pixels (scale s f, centroid (c - centre) / f): H = T'_c^-1 Gn T'_r directly.
    """
    f = cam.f
    c_c, c_r = (h.c_c - cam.centre) / f[:, None], h.c_r - cam.centre
    H = conjugate(1.0 / (f * h.s_c), c_c, h.Gn, f * h.s_r, -h.s_r[:, None] * c_r)
    s = middle_singular_value(H) * np.where(H[:, 2, 2] < 0, -1.0, 1.0)
    return H / s[:, None, None]


def visual_error(H: np.ndarray, Z_r: np.ndarray) -> np.ndarray:
    """e = (I - H) P_r with P_r = (0, 0, Z_r), (N, 3)."""
    e = -Z_r[:, None] * H[:, :, 2]
    e[:, 2] += Z_r
    return e
