"""Truth plant: HOME-I 6-DOF dynamics in relative-velocity form (model.md sec. 2), RK4 step.

State x = [eta, nu_r] of shape (N, 12): eta = [x, y, z, phi, theta, psi] (NED, ZYX Euler),
nu_r = [u_r, v_r, w, p, q, r] relative to the water, in the body frame.
"""

from __future__ import annotations

import numpy as np

from dockctl.sim.frames import cross
from dockctl.vehicle import Plant


def coriolis(M: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """C(nu) nu of the total mass matrix, Fossen's skew-symmetric form, (N, 6).

    a1 = M11 n1 + M12 n2, a2 = M21 n1 + M22 n2;  C(nu) nu = [n2 x a1 ; n1 x a1 + n2 x a2].
    """
    a = np.matmul(M, nu[:, :, None])[:, :, 0]
    n1, n2, a1, a2 = nu[:, :3], nu[:, 3:], a[:, :3], a[:, 3:]
    return np.concatenate([cross(n2, a1), cross(n1, a1) + cross(n2, a2)], axis=1)


def rhs(x: np.ndarray, tau: np.ndarray, plant: Plant, v_c_n: np.ndarray) -> np.ndarray:
    """x_dot for state x (N, 12), applied tau (N, 6), current v_c_n (N, 3) in NED.

    eta_dot = J(eta) (nu_r + nu_c): the position rate is R nu_r[:3] + v_c_n since
    nu_c = R^T v_c_n; M nu_r_dot = tau - C(nu_r) nu_r - D nu_r - g(eta).
    """
    phi, theta, psi = x[:, 3], x[:, 4], x[:, 5]
    u, v, w, p, q, r = (x[:, 6 + i] for i in range(6))
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    xdot = np.empty_like(x)
    xdot[:, 0] = cp * ct * u + (cp * st * sf - sp * cf) * v + (sp * sf + cp * cf * st) * w
    xdot[:, 1] = sp * ct * u + (cp * cf + sf * st * sp) * v + (st * sp * cf - cp * sf) * w
    xdot[:, 2] = -st * u + ct * sf * v + ct * cf * w
    xdot[:, :3] += v_c_n
    xdot[:, 3] = p + (sf * q + cf * r) * st / ct
    xdot[:, 4] = cf * q - sf * r
    xdot[:, 5] = (sf * q + cf * r) / ct
    nu = x[:, 6:]
    force = tau - coriolis(plant.M, nu) - plant.D * nu
    # g(eta) = [0, 0, 0, z_g W cos(theta) sin(phi), z_g W sin(theta), 0]
    force[:, 3] -= plant.zg_W * ct * sf
    force[:, 4] -= plant.zg_W * st
    xdot[:, 6:] = np.matmul(plant.M_inv, force[:, :, None])[:, :, 0]
    return xdot


def rk4_step(
    x: np.ndarray, tau: np.ndarray, plant: Plant, v_c_n: np.ndarray, dt: float | np.ndarray
) -> np.ndarray:
    """One classical RK4 step with tau held over the step (zero-order hold)."""
    h = np.asarray(dt)[..., None] if np.ndim(dt) else dt
    k1 = rhs(x, tau, plant, v_c_n)
    k2 = rhs(x + 0.5 * h * k1, tau, plant, v_c_n)
    k3 = rhs(x + 0.5 * h * k2, tau, plant, v_c_n)
    k4 = rhs(x + h * k3, tau, plant, v_c_n)
    return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def kinetic_energy(M: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """T = 1/2 nu^T M nu, (N,)."""
    return 0.5 * np.einsum("ni,nij,nj->n", nu, M, nu)
