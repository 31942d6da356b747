"""Step 2, vertical visual-servo docking (model.md sec. 5, paper sec. 3.2).

Visual error e = (e_u, e_v, e_w) = P_r - P, its kinematics, kinematic law (31), adaptive
dynamic law (38)/(39) on the reduced 4-DOF model (13), and a yaw hold. c is the case's
constants record (core.layout.CONSTANTS).
"""

from __future__ import annotations

import math

import numpy as np

from dockctl.sim.core.frames import wrap
from dockctl.sim.core.jit import njit
from dockctl.sim.core.predock import known_drag

H_FLOOR = 0.05  # h = max(Z_r - e_w, H_FLOOR) [m]


@njit
def geometric_error(c, x: np.ndarray, R: np.ndarray, e: np.ndarray) -> None:
    """e = P_r - P of the true pose: P = R^T (platform - position), P_r = (0, 0, Z_r)."""
    d0, d1, d2 = c.platform[0] - x[0], c.platform[1] - x[1], c.platform[2] - x[2]
    for i in range(3):
        e[i] = -(R[0, i] * d0 + R[1, i] * d1 + R[2, i] * d2)
    e[2] += c.Z_r


@njit
def error_rate(e: np.ndarray, Z_r: float, nu: np.ndarray, nu_c: np.ndarray, out: np.ndarray):
    """out = e_dot, for dead reckoning, from velocities nu (6,) and the current nu_c (3,).

    e = P_r - P and P_dot = -omega x P - (nu_r + nu_c)[:3], so e_dot = omega x P + nu_r + nu_c
    with P = (-e_u, -e_v, Z_r - e_w). With q = r = 0 this is sec. 5's kinematics; the pitch
    rate q matters early in step 2, where it would bias a prediction over a camera frame.
    """
    e_u, e_v, e_w = e[0], e[1], e[2]
    u, v, w, p, q, r = nu[0], nu[1], nu[2], nu[3], nu[4], nu[5]
    h = Z_r - e_w
    out[0] = u + nu_c[0] + q * h + r * e_v
    out[1] = v + nu_c[1] - p * h - r * e_u
    out[2] = w + nu_c[2] - p * e_v + q * e_u


@njit
def kinematic_law(
    e: np.ndarray, v_r: float, p: float, u_w: float, v_w: float, c
) -> tuple[float, float, float]:
    """(alpha_u2, alpha_p, alpha_w), the virtual surge speed, roll rate and heave speed (31)."""
    e_u, e_v, e_w = e[0], e[1], e[2]
    h = max(c.Z_r - e_w, H_FLOOR)
    alpha_u2 = -c.k_eu * e_u - u_w
    alpha_p = (v_r + v_w) / h + c.k_ev * e_v
    alpha_w = e_v * p - c.k_ew * (e_w - c.Z_r) + c.w_0
    return alpha_u2, alpha_p, alpha_w


@njit
def dynamic_law(
    theta_v_hat: np.ndarray,
    alpha_dot: np.ndarray,
    e: np.ndarray,
    nu: np.ndarray,
    phi: float,
    z: np.ndarray,
    c,
    theta_v_hat_dot: np.ndarray,
) -> tuple[float, float, float]:
    """(tau_u, tau_w, tau_p) of the adaptive law (38), (39); theta^_v_dot = Gamma_v Phi_v into
    theta_v_hat_dot, with theta_v = [m_u, d_u, m_p, m_vw, d_p, m_w, m_v, d_w].

    alpha_dot and z are the (surge, roll, heave) triples (alpha_u2_dot, alpha_p_dot,
    alpha_w_dot) and (z_u2, z_p, z_w); nu the measured velocities.
    """
    m_u, d_u, m_p, m_vw, d_p, m_w, m_v, d_w = theta_v_hat
    au_dot, ap_dot, aw_dot = alpha_dot[0], alpha_dot[1], alpha_dot[2]
    z_u2, z_p, z_w = z[0], z[1], z[2]
    u_r, v_r, w, p = nu[0], nu[1], nu[2], nu[3]
    e_u, e_w = e[0], e[2]
    tau_u = m_u * au_dot + d_u * u_r - e_u - c.k_tu2 * z_u2
    tau_p = (
        m_p * ap_dot
        - m_vw * v_r * w
        + d_p * p
        + c.m_zg * p * w
        + c.zgW_nom * math.sin(phi)
        - c.k_tp * z_p
    )
    tau_w = m_w * aw_dot + m_v * v_r * p + d_w * w - c.m_zg * p * p - (e_w - c.Z_r) - c.k_tw * z_w
    tau_u = tau_u + known_drag(c.Dq_nom[0], u_r)
    tau_w = tau_w + known_drag(c.Dq_nom[2], w)
    tau_p = tau_p + known_drag(c.Dq_nom[3], p)
    Gv = c.Gamma_v
    theta_v_hat_dot[0] = Gv[0] * (-z_u2 * au_dot)
    theta_v_hat_dot[1] = Gv[1] * (-z_u2 * u_r)
    theta_v_hat_dot[2] = Gv[2] * (-z_p * ap_dot)
    theta_v_hat_dot[3] = Gv[3] * (z_p * v_r * w)
    theta_v_hat_dot[4] = Gv[4] * (-z_p * p)
    theta_v_hat_dot[5] = Gv[5] * (-z_w * aw_dot)
    theta_v_hat_dot[6] = Gv[6] * (-z_w * v_r * p)
    theta_v_hat_dot[7] = Gv[7] * (-z_w * w)
    return tau_u, tau_w, tau_p


@njit
def yaw_hold(psi: float, psi_ref: float, r: float, c) -> float:
    """tau_r holding the heading of the switch (not in the paper)."""
    return -c.k_psi * wrap(psi - psi_ref) - c.k_rr * r
