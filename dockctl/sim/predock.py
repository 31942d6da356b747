"""Step 1, pre-docking dynamic positioning (model.md sec. 4, paper sec. 3.1).

Current observer (19), kinematic law (20), adaptive dynamic law (25)/(28) and the auxiliary
depth-hold and roll-damping loops. All arrays are batched, case axis first.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from dockctl.sim.frames import wrap

EPS_FLOOR = 0.05  # 1/eps is evaluated as 1/max(eps, EPS_FLOOR) [m]


class ObserverGains(NamedTuple):
    k_ox1: np.ndarray
    k_oy1: np.ndarray
    k_ox2: np.ndarray
    k_oy2: np.ndarray


class ObserverState(NamedTuple):
    x_hat: np.ndarray  # (N,) [m]
    y_hat: np.ndarray  # (N,) [m]
    v_wx: np.ndarray  # (N,) estimated current, north [m/s]
    v_wy: np.ndarray  # (N,) estimated current, east [m/s]


class PredockGains(NamedTuple):
    k_u: np.ndarray
    k_r: np.ndarray
    k_tu: np.ndarray
    k_tr: np.ndarray
    Gamma: np.ndarray  # (N, 6) diagonal of the adaptation gain
    k_z: np.ndarray
    k_w: np.ndarray
    k_phi: np.ndarray
    k_p: np.ndarray


def observer_step(
    obs: ObserverState,
    k: ObserverGains,
    x: np.ndarray,
    y: np.ndarray,
    x_dot_r: np.ndarray,
    y_dot_r: np.ndarray,
    dt: np.ndarray,
) -> ObserverState:
    """Advance the current observer (19) by one forward-Euler step.

    (x_dot_r, y_dot_r) is the NED horizontal rate of the relative velocity: in step 1 (19)'s
    (u_r cos psi - v_r sin psi, u_r sin psi + v_r cos psi), the paper's level-vehicle model; in
    step 2 the first two rows of R(Theta) nu_r, because there the vehicle rolls on purpose while
    it descends, and (19) would read the descent as current (0.05 m/s of spurious current and
    a 0.1 m landing offset in the paper's step-2 run).
    """
    x_t = x - obs.x_hat
    y_t = y - obs.y_hat
    return ObserverState(
        x_hat=obs.x_hat + dt * (x_dot_r + obs.v_wx + k.k_ox1 * x_t),
        y_hat=obs.y_hat + dt * (y_dot_r + obs.v_wy + k.k_oy1 * y_t),
        v_wx=obs.v_wx + dt * k.k_ox2 * x_t,
        v_wy=obs.v_wy + dt * k.k_oy2 * y_t,
    )


def current_estimate(obs: ObserverState) -> tuple[np.ndarray, np.ndarray]:
    """(V^_w, psi^_w): estimated current speed [m/s] and direction [rad]."""
    return np.hypot(obs.v_wx, obs.v_wy), np.arctan2(obs.v_wy, obs.v_wx)


def position_errors(
    x: np.ndarray, y: np.ndarray, psi: np.ndarray, x_d: np.ndarray, y_d: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(eps, gamma): distance to the DP target and its bearing relative to the heading."""
    eps = np.hypot(x - x_d, y - y_d)
    gamma = wrap(np.arctan2(y_d - y, x_d - x) - psi)
    return eps, gamma


def kinematic_law(
    eps: np.ndarray,
    gamma: np.ndarray,
    psi: np.ndarray,
    v_r: np.ndarray,
    V_hat: np.ndarray,
    psi_w_hat: np.ndarray,
    k: PredockGains,
) -> tuple[np.ndarray, np.ndarray]:
    """(alpha_u, alpha_r), the virtual surge speed and yaw rate (20)."""
    inv_eps = 1.0 / np.maximum(eps, EPS_FLOOR)
    cg = np.cos(gamma)
    alpha_u = k.k_u * eps - V_hat * np.cos(psi - psi_w_hat)
    alpha_r = (
        k.k_r * gamma
        + k.k_u * np.sin(gamma)
        - v_r * cg * inv_eps
        + V_hat * np.sin(psi - psi_w_hat) * cg * inv_eps
    )
    return alpha_u, alpha_r


def dynamic_law(
    theta_hat: np.ndarray,
    alpha_u_dot: np.ndarray,
    alpha_r_dot: np.ndarray,
    u_r: np.ndarray,
    v_r: np.ndarray,
    r: np.ndarray,
    z_u: np.ndarray,
    z_r: np.ndarray,
    eps: np.ndarray,
    gamma: np.ndarray,
    k: PredockGains,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(tau_u, tau_r, theta_hat_dot) of the adaptive backstepping law (25), (28).

    theta = [m_u, m_v, d_u, m_r, m_uv, d_r]; theta^_dot = Gamma Phi.
    """
    m_u, m_v, d_u, m_r, m_uv, d_r = theta_hat.T
    inv_eps = 1.0 / np.maximum(eps, EPS_FLOOR)
    tau_u = m_u * alpha_u_dot - m_v * v_r * r + d_u * u_r - gamma * np.sin(gamma) * inv_eps
    tau_u = tau_u - k.k_tu * z_u
    tau_r = m_r * alpha_r_dot - m_uv * u_r * v_r + d_r * r + gamma - k.k_tr * z_r
    Phi = np.stack(
        [
            -z_u * alpha_u_dot,
            z_u * v_r * r,
            -z_u * u_r,
            -z_r * alpha_r_dot,
            z_r * u_r * v_r,
            -z_r * r,
        ],
        axis=1,
    )
    return tau_u, tau_r, k.Gamma * Phi


def auxiliary_loops(
    z: np.ndarray, z_dp: np.ndarray, w: np.ndarray, phi: np.ndarray, p: np.ndarray, k: PredockGains
) -> tuple[np.ndarray, np.ndarray]:
    """(tau_w, tau_p): depth hold on the DP plane and roll damping (not in the paper)."""
    return -k.k_z * (z - z_dp) - k.k_w * w, -k.k_phi * phi - k.k_p * p
