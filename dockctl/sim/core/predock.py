"""Step 1, pre-docking dynamic positioning (model.md sec. 4, paper sec. 3.1).

Current observer (19), kinematic law (20), adaptive dynamic law (25)/(28) and the auxiliary
depth-hold and roll-damping loops. c is the case's constants record (core.layout.CONSTANTS).
"""

from __future__ import annotations

import math

import numpy as np

from dockctl.sim.core.frames import wrap
from dockctl.sim.core.jit import njit

EPS_FLOOR = 0.05  # 1/eps is evaluated as 1/max(eps, EPS_FLOOR) [m]


@njit
def observer_step(s, c, x: float, y: float, x_dot_r: float, y_dot_r: float) -> None:
    """Advance the current observer (19) by one forward-Euler step.

    (x_dot_r, y_dot_r) is the NED horizontal rate of the relative velocity: in step 1 (19)'s
    (u_r cos psi - v_r sin psi, u_r sin psi + v_r cos psi), the paper's level-vehicle model; in
    step 2 the first two rows of R(Theta) nu_r, because there the vehicle rolls on purpose while
    it descends, and (19) would read the descent as current (0.05 m/s of spurious current and
    a 0.1 m landing offset in the paper's step-2 run).
    """
    x_t = x - s.x_hat
    y_t = y - s.y_hat
    dt = c.dt
    s.x_hat = s.x_hat + dt * (x_dot_r + s.v_wx + c.k_ox1 * x_t)
    s.y_hat = s.y_hat + dt * (y_dot_r + s.v_wy + c.k_oy1 * y_t)
    s.v_wx = s.v_wx + dt * c.k_ox2 * x_t
    s.v_wy = s.v_wy + dt * c.k_oy2 * y_t


@njit
def current_estimate(v_wx: float, v_wy: float) -> tuple[float, float]:
    """(V^_w, psi^_w): estimated current speed [m/s] and direction [rad]."""
    return math.hypot(v_wx, v_wy), math.atan2(v_wy, v_wx)


@njit
def position_errors(x: float, y: float, psi: float, x_d: float, y_d: float) -> tuple[float, float]:
    """(eps, gamma): distance to the DP target and its bearing relative to the heading."""
    return math.hypot(x - x_d, y - y_d), wrap(math.atan2(y_d - y, x_d - x) - psi)


@njit
def kinematic_law(
    eps: float, gamma: float, psi: float, v_r: float, V_hat: float, psi_w_hat: float, c
) -> tuple[float, float]:
    """(alpha_u, alpha_r), the virtual surge speed and yaw rate (20)."""
    inv_eps = 1.0 / max(eps, EPS_FLOOR)
    cg = math.cos(gamma)
    alpha_u = c.k_u * eps - V_hat * math.cos(psi - psi_w_hat)
    alpha_r = (
        c.k_r * gamma
        + c.k_u * math.sin(gamma)
        - v_r * cg * inv_eps
        + V_hat * math.sin(psi - psi_w_hat) * cg * inv_eps
    )
    return alpha_u, alpha_r


@njit
def known_drag(dq: float, v: float) -> float:
    """The vehicle file's quadratic damping dq |v| v, which the laws' linear models (12),
    (13) lack: known, as the nominal model is, beside the adapted linear damping (sec. 2.4).
    Zero for HOME-I, whose sums then stay as they were."""
    return dq * abs(v) * v if dq != 0.0 else 0.0


@njit
def dynamic_law(
    theta_hat: np.ndarray,
    alpha_u_dot: float,
    alpha_r_dot: float,
    u_r: float,
    v_r: float,
    r: float,
    z_u: float,
    z_r: float,
    eps: float,
    gamma: float,
    c,
    theta_hat_dot: np.ndarray,
) -> tuple[float, float]:
    """(tau_u, tau_r) of the adaptive backstepping law (25), (28); theta^_dot = Gamma Phi
    into theta_hat_dot, with theta = [m_u, m_v, d_u, m_r, m_uv, d_r]."""
    m_u, m_v, d_u, m_r, m_uv, d_r = theta_hat
    inv_eps = 1.0 / max(eps, EPS_FLOOR)
    tau_u = m_u * alpha_u_dot - m_v * v_r * r + d_u * u_r - gamma * math.sin(gamma) * inv_eps
    tau_u = tau_u - c.k_tu * z_u
    tau_r = m_r * alpha_r_dot - m_uv * u_r * v_r + d_r * r + gamma - c.k_tr * z_r
    tau_u = tau_u + known_drag(c.Dq_nom[0], u_r)
    tau_r = tau_r + known_drag(c.Dq_nom[5], r)
    G = c.Gamma
    theta_hat_dot[0] = G[0] * (-z_u * alpha_u_dot)
    theta_hat_dot[1] = G[1] * (z_u * v_r * r)
    theta_hat_dot[2] = G[2] * (-z_u * u_r)
    theta_hat_dot[3] = G[3] * (-z_r * alpha_r_dot)
    theta_hat_dot[4] = G[4] * (z_r * u_r * v_r)
    theta_hat_dot[5] = G[5] * (-z_r * r)
    return tau_u, tau_r


@njit
def auxiliary_loops(
    z: float, z_hold: float, w: float, phi: float, p: float, c
) -> tuple[float, float]:
    """(tau_w, tau_p): depth hold (on the DP plane, or where sec. 7's search has lowered it)
    and roll damping (not in the paper)."""
    return -c.k_z * (z - z_hold) - c.k_w * w, -c.k_phi * phi - c.k_p * p
