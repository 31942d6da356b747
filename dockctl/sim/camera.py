"""Downward pinhole camera, platform pattern and homography-based visual error (model.md sec. 6).

The homography is fitted by the normalised DLT with G_33 = 1 as an 8-unknown least-squares
problem solved through its normal equations: a batched (N, 8, 8) solve instead of a batched
SVD of (N, 2P, 9), exact with noise-free pixels and as accurate with noise. The Euclidean
homography's middle singular value comes from the closed-form eigenvalues of H^T H.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

_COLLINEAR_TOL = 1e-9  # relative tolerance of the collinearity determinant


class CameraParams(NamedTuple):
    """Batched camera constants; P is the padded number of pattern points."""

    K: np.ndarray  # (N, 3, 3) intrinsics
    K_inv: np.ndarray  # (N, 3, 3)
    width: np.ndarray  # (N,) [px]
    height: np.ndarray  # (N,) [px]
    points_n: np.ndarray  # (N, P, 3) pattern points in NED [m]
    points_valid: np.ndarray  # (N, P) False for padding
    pixel_noise: np.ndarray  # (N,) [px]


def intrinsics(width: float, height: float, hfov_deg: float) -> np.ndarray:
    """K of a pinhole camera with the principal point at the image centre, (3, 3)."""
    f = 0.5 * width / np.tan(0.5 * np.radians(hfov_deg))
    return np.array([[f, 0.0, 0.5 * width], [0.0, f, 0.5 * height], [0.0, 0.0, 1.0]])


def pattern_points(grid: int, span: float, nested_side: float) -> np.ndarray:
    """Pattern in the platform plane, centred on the platform, (P, 2) [m]: grid + nested square."""
    g = np.linspace(-0.5 * span, 0.5 * span, grid)
    pts = [np.array([(a, b) for a in g for b in g])]
    if nested_side > 0:
        s = 0.5 * nested_side
        pts.append(np.array([(-s, -s), (-s, s), (s, -s), (s, s)]))
    return np.concatenate(pts)


def project(
    points_n: np.ndarray, R: np.ndarray, pos: np.ndarray, cam: CameraParams
) -> tuple[np.ndarray, np.ndarray]:
    """Pixels (N, P, 2) and visibility (N, P) of NED points seen from pose (R, pos).

    The camera frame is the body frame: X_c = R^T (X_n - pos). A point is visible when it is in
    front of the camera and inside the image.
    """
    X = np.matmul(points_n - pos[:, None, :], R)
    Z = X[..., 2]
    in_front = Z > 1e-6
    Zs = np.where(in_front, Z, 1.0)
    f, cu, cv = cam.K[:, 0, 0, None], cam.K[:, 0, 2, None], cam.K[:, 1, 2, None]
    uv = np.stack([f * X[..., 0] / Zs + cu, f * X[..., 1] / Zs + cv], axis=-1)
    inside = (
        (uv[..., 0] >= 0)
        & (uv[..., 0] <= cam.width[:, None])
        & (uv[..., 1] >= 0)
        & (uv[..., 1] <= cam.height[:, None])
    )
    return uv, in_front & inside & cam.points_valid


def _collinear(n: np.ndarray, sx, sy, sxx, sxy, syy, scale2: np.ndarray) -> np.ndarray:
    """True where the weighted point set with these moments lies on one line."""
    det = (n * sxx - sx * sx) * (n * syy - sy * sy) - (n * sxy - sx * sy) ** 2
    return det <= _COLLINEAR_TOL * (n * n * scale2) ** 2


def general_position(pts: np.ndarray, w: np.ndarray) -> np.ndarray:
    """True where the points with w > 0 contain 4 points no 3 of which are collinear, (N,).

    A planar set of 4 or more points has that property exactly when it is not contained in a
    line plus one point, so it suffices to test the whole set and each leave-one-out subset.
    """
    x, y = pts[..., 0], pts[..., 1]
    n = w.sum(axis=1)
    m = [np.sum(w * t, axis=1) for t in (x, y, x * x, x * y, y * y)]
    scale2 = np.max(w * (x * x + y * y), axis=1) + 1e-300
    bad = _collinear(n, *m, scale2)
    loo = [mk[:, None] - w * t for mk, t in zip(m, (x, y, x * x, x * y, y * y), strict=True)]
    bad_loo = _collinear(n[:, None] - w, *loo, scale2[:, None]) & (w > 0)
    return (n >= 4) & ~bad & ~bad_loo.any(axis=1)


def _normalising_transform(m: np.ndarray, w: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Hartley similarity T (N, 3, 3): weighted centroid to origin, mean distance sqrt(2)."""
    c = np.sum(w[..., None] * m, axis=1) / n[:, None]
    d = np.sum(w * np.linalg.norm(m - c[:, None, :], axis=-1), axis=1) / n
    s = np.sqrt(2.0) / np.maximum(d, 1e-12)
    T = np.zeros(n.shape + (3, 3))
    T[:, 0, 0] = T[:, 1, 1] = s
    T[:, :2, 2] = -s[:, None] * c
    T[:, 2, 2] = 1.0
    return T


def _apply(T: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Apply the homogeneous transform T (N, 3, 3) to pixels m (N, P, 2)."""
    q = np.matmul(m, T[:, :2, :2].transpose(0, 2, 1)) + T[:, None, :2, 2]
    den = m[..., 0] * T[:, None, 2, 0] + m[..., 1] * T[:, None, 2, 1] + T[:, None, 2, 2]
    return q / den[..., None]


def fit_homography(
    m_r: np.ndarray, m_c: np.ndarray, w: np.ndarray, ok: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Pixel homography G (N, 3, 3), m_c ~ G m_r, from weighted correspondences (N, P, 2).

    Returns G and the RMS reprojection residual [px]; cases with ok False get G = I.
    """
    n = np.maximum(w.sum(axis=1), 1.0)
    T_r = _normalising_transform(m_r, w, n)
    T_c = _normalising_transform(m_c, w, n)
    a = _apply(T_r, m_r)
    b = _apply(T_c, m_c)
    x, y, xp, yp = a[..., 0], a[..., 1], b[..., 0], b[..., 1]
    one, zero = w, np.zeros_like(w)
    # rows of A, weighted by w so that invisible points drop out
    r1 = np.stack([x * w, y * w, one, zero, zero, zero, -x * xp * w, -y * xp * w], axis=-1)
    r2 = np.stack([zero, zero, zero, x * w, y * w, one, -x * yp * w, -y * yp * w], axis=-1)
    A = np.concatenate([r1, r2], axis=1)
    rhs = np.concatenate([xp * w, yp * w], axis=1)
    AtA = np.matmul(A.transpose(0, 2, 1), A)
    Atb = np.matmul(A.transpose(0, 2, 1), rhs[..., None])[..., 0]
    AtA[~ok] = np.eye(8)
    Atb[~ok] = 0.0
    h = np.linalg.solve(AtA, Atb[..., None])[..., 0]
    Gn = np.concatenate([h, np.ones(h.shape[:1] + (1,))], axis=1).reshape(-1, 3, 3)
    Gn[~ok] = np.eye(3)
    G = np.matmul(np.linalg.inv(T_c), np.matmul(Gn, T_r))
    G[~ok] = np.eye(3)
    res = _apply(G, m_r) - m_c
    rms = np.sqrt(np.sum(w * np.sum(res * res, axis=-1), axis=1) / n)
    return G, np.where(ok, rms, 0.0)


def middle_singular_value(H: np.ndarray) -> np.ndarray:
    """sigma_2 of H (N, 3, 3) from the closed-form eigenvalues of the symmetric H^T H."""
    A = np.matmul(H.transpose(0, 2, 1), H)
    q = np.trace(A, axis1=1, axis2=2) / 3.0
    p1 = A[:, 0, 1] ** 2 + A[:, 0, 2] ** 2 + A[:, 1, 2] ** 2
    p2 = (A[:, 0, 0] - q) ** 2 + (A[:, 1, 1] - q) ** 2 + (A[:, 2, 2] - q) ** 2 + 2.0 * p1
    p = np.sqrt(p2 / 6.0)
    ps = np.where(p > 1e-15 * np.maximum(q, 1e-300), p, 1.0)
    B = (A - q[:, None, None] * np.eye(3)) / ps[:, None, None]
    r = np.clip(np.linalg.det(B) / 2.0, -1.0, 1.0)
    ang = np.arccos(r) / 3.0
    lam1 = q + 2.0 * ps * np.cos(ang)
    lam3 = q + 2.0 * ps * np.cos(ang + 2.0 * np.pi / 3.0)
    lam2 = np.where(p > 1e-15 * np.maximum(q, 1e-300), 3.0 * q - lam1 - lam3, q)
    return np.sqrt(np.maximum(lam2, 0.0))


def euclidean_homography(G: np.ndarray, cam: CameraParams) -> np.ndarray:
    """H = K^-1 G K scaled to unit middle singular value, with positive depth of the centre."""
    H = np.matmul(cam.K_inv, np.matmul(G, cam.K))
    s = middle_singular_value(H) * np.where(H[:, 2, 2] < 0, -1.0, 1.0)
    return H / s[:, None, None]


def visual_error(H: np.ndarray, Z_r: np.ndarray) -> np.ndarray:
    """e = (I - H) P_r with P_r = (0, 0, Z_r), (N, 3)."""
    e = -Z_r[:, None] * H[:, :, 2]
    e[:, 2] += Z_r
    return e
