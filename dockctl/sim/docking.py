"""Step 2, vertical visual-servo docking (model.md sec. 5, paper sec. 3.2).

Visual error e = (e_u, e_v, e_w) = P_r - P, kinematic law (31), adaptive dynamic law
(38)/(39) on the reduced 4-DOF model (13), and a yaw hold. Batched, case axis first.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from dockctl.sim.frames import wrap
from dockctl.vehicle import M_ZG, G

H_FLOOR = 0.05  # h = max(Z_r - e_w, H_FLOOR) [m]


class DockingGains(NamedTuple):
    k_eu: np.ndarray
    k_ev: np.ndarray
    k_ew: np.ndarray
    k_tu2: np.ndarray
    k_tw: np.ndarray
    k_tp: np.ndarray
    w_0: np.ndarray
    Gamma_v: np.ndarray  # (N, 8) diagonal of the adaptation gain
    k_psi: np.ndarray
    k_rr: np.ndarray


def geometric_error(P: np.ndarray, Z_r: np.ndarray) -> np.ndarray:
    """e = P_r - P with P_r = (0, 0, Z_r), P the platform centre in the camera frame, (N, 3)."""
    e = -P
    e[:, 2] += Z_r
    return e


def error_rate(e: np.ndarray, Z_r: np.ndarray, nu_r: np.ndarray, nu_c: np.ndarray) -> np.ndarray:
    """e_dot (N, 3) for dead reckoning, from relative velocities nu_r (N, 6), current nu_c (N, 3).

    e = P_r - P and P_dot = -omega x P - (nu_r + nu_c)[:3], so e_dot = omega x P + nu_r + nu_c
    with P = (-e_u, -e_v, Z_r - e_w). With q = r = 0 this is sec. 5's kinematics; the pitch
    rate q matters early in step 2, where it would bias a prediction over a camera frame.
    """
    e_u, e_v, e_w = e[:, 0], e[:, 1], e[:, 2]
    u, v, w, p, q, r = nu_r.T
    h = Z_r - e_w
    return np.stack(
        [
            u + nu_c[:, 0] + q * h + r * e_v,
            v + nu_c[:, 1] - p * h - r * e_u,
            w + nu_c[:, 2] - p * e_v + q * e_u,
        ],
        axis=1,
    )


def kinematic_law(
    e: np.ndarray,
    Z_r: np.ndarray,
    v_r: np.ndarray,
    p: np.ndarray,
    u_w: np.ndarray,
    v_w: np.ndarray,
    k: DockingGains,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(alpha_u2, alpha_p, alpha_w), the virtual surge speed, roll rate and heave speed (31)."""
    e_u, e_v, e_w = e[:, 0], e[:, 1], e[:, 2]
    h = np.maximum(Z_r - e_w, H_FLOOR)
    alpha_u2 = -k.k_eu * e_u - u_w
    alpha_p = (v_r + v_w) / h + k.k_ev * e_v
    alpha_w = e_v * p - k.k_ew * (e_w - Z_r) + k.w_0
    return alpha_u2, alpha_p, alpha_w


def dynamic_law(
    theta_v_hat: np.ndarray,
    alpha_dot: tuple[np.ndarray, np.ndarray, np.ndarray],
    e: np.ndarray,
    Z_r: np.ndarray,
    u_r: np.ndarray,
    v_r: np.ndarray,
    w: np.ndarray,
    p: np.ndarray,
    phi: np.ndarray,
    z: tuple[np.ndarray, np.ndarray, np.ndarray],
    k: DockingGains,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(tau_u, tau_w, tau_p, theta_v_hat_dot) of the adaptive law (38), (39).

    theta_v = [m_u, d_u, m_p, m_vw, d_p, m_w, m_v, d_w]; alpha_dot and z are the
    (surge, roll, heave) triples (alpha_u2_dot, alpha_p_dot, alpha_w_dot), (z_u2, z_p, z_w).
    """
    m_u, d_u, m_p, m_vw, d_p, m_w, m_v, d_w = theta_v_hat.T
    au_dot, ap_dot, aw_dot = alpha_dot
    z_u2, z_p, z_w = z
    e_u, e_w = e[:, 0], e[:, 2]
    tau_u = m_u * au_dot + d_u * u_r - e_u - k.k_tu2 * z_u2
    tau_p = (
        m_p * ap_dot
        - m_vw * v_r * w
        + d_p * p
        + M_ZG * p * w
        + M_ZG * G * np.sin(phi)
        - k.k_tp * z_p
    )
    tau_w = m_w * aw_dot + m_v * v_r * p + d_w * w - M_ZG * p * p - (e_w - Z_r) - k.k_tw * z_w
    Phi_v = np.stack(
        [
            -z_u2 * au_dot,
            -z_u2 * u_r,
            -z_p * ap_dot,
            z_p * v_r * w,
            -z_p * p,
            -z_w * aw_dot,
            -z_w * v_r * p,
            -z_w * w,
        ],
        axis=1,
    )
    return tau_u, tau_w, tau_p, k.Gamma_v * Phi_v


def yaw_hold(psi: np.ndarray, psi_ref: np.ndarray, r: np.ndarray, k: DockingGains) -> np.ndarray:
    """tau_r holding the heading of the switch (not in the paper)."""
    return -k.k_psi * wrap(psi - psi_ref) - k.k_rr * r
