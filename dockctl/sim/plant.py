"""Truth plant: HOME-I 6-DOF dynamics in relative-velocity form (model.md sec. 2), RK4 step.

State x = [eta, nu_r] of shape (N, 12): eta = [x, y, z, phi, theta, psi] (NED, ZYX Euler),
nu_r = [u_r, v_r, w, p, q, r] relative to the water, in the body frame. Inside, the right-hand
side works on component rows (12, N), contiguous per component, which is what makes a batched
step cheap; the public functions keep the case axis first.
"""

from __future__ import annotations

import numpy as np

from dockctl.vehicle import Plant, mass_solve, mass_times


def _cross(a: np.ndarray, b: np.ndarray) -> list[np.ndarray]:
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _coriolis_rows(plant: Plant, nu: np.ndarray) -> np.ndarray:
    """C(nu) nu of the total mass matrix in rows (6, N), Fossen's skew-symmetric form.

    a1 = M11 n1 + M12 n2, a2 = M21 n1 + M22 n2;  C(nu) nu = [n2 x a1 ; n1 x a1 + n2 x a2].
    """
    a = mass_times(plant, nu)
    n1, n2, a1, a2 = nu[:3], nu[3:], a[:3], a[3:]
    c1, c2, c3 = _cross(n1, a1), _cross(n2, a2), _cross(n2, a1)
    return np.array([*c3, c1[0] + c2[0], c1[1] + c2[1], c1[2] + c2[2]])


def _rhs_rows(s: np.ndarray, tau: np.ndarray, plant: Plant, v_c: np.ndarray) -> np.ndarray:
    """x_dot in rows (12, N) for state rows s (12, N), tau rows (6, N), current rows (3, N)."""
    phi, theta, psi = s[3], s[4], s[5]
    u, v, w, p, q, r = s[6], s[7], s[8], s[9], s[10], s[11]
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    out = np.empty_like(s)
    # eta_dot = J(eta)(nu_r + nu_c); the position rate is R nu_r[:3] + v_c_n since nu_c = R^T v_c_n
    out[0] = cp * ct * u + (cp * st * sf - sp * cf) * v + (sp * sf + cp * cf * st) * w + v_c[0]
    out[1] = sp * ct * u + (cp * cf + sf * st * sp) * v + (st * sp * cf - cp * sf) * w + v_c[1]
    out[2] = -st * u + ct * sf * v + ct * cf * w + v_c[2]
    sq_cr = sf * q + cf * r
    out[3] = p + sq_cr * st / ct
    out[4] = cf * q - sf * r
    out[5] = sq_cr / ct
    nu = s[6:]
    force = tau - _coriolis_rows(plant, nu) - plant.D_rows * nu
    # g(eta) = [0, 0, 0, z_g W cos(theta) sin(phi), z_g W sin(theta), 0]
    force[3] -= plant.zg_W * ct * sf
    force[4] -= plant.zg_W * st
    out[6:] = mass_solve(plant, force)
    return out


def rhs(x: np.ndarray, tau: np.ndarray, plant: Plant, v_c_n: np.ndarray) -> np.ndarray:
    """x_dot (N, 12) for state x (N, 12), applied tau (N, 6), current v_c_n (N, 3) in NED.

    M nu_r_dot + C(nu_r) nu_r + D nu_r + g(eta) = tau;  eta_dot = J(eta) (nu_r + nu_c).
    """
    s, tr, vc = _rows3(x, tau, v_c_n)
    return _rhs_rows(s, tr, plant, vc).T


def _rows3(x: np.ndarray, tau: np.ndarray, v_c_n: np.ndarray):
    return (np.ascontiguousarray(a.T) for a in (x, tau, v_c_n))


def rk4_step(
    x: np.ndarray, tau: np.ndarray, plant: Plant, v_c_n: np.ndarray, dt: np.ndarray
) -> np.ndarray:
    """One classical RK4 step of every case, tau held over the step (zero-order hold), (N, 12)."""
    s, tr, vc = _rows3(x, tau, v_c_n)
    h = np.asarray(dt, float) * np.ones(s.shape[1])
    k1 = _rhs_rows(s, tr, plant, vc)
    k2 = _rhs_rows(s + (0.5 * h) * k1, tr, plant, vc)
    k3 = _rhs_rows(s + (0.5 * h) * k2, tr, plant, vc)
    k4 = _rhs_rows(s + h * k3, tr, plant, vc)
    return (s + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)).T


def coriolis(plant: Plant, nu: np.ndarray) -> np.ndarray:
    """C(nu) nu for velocities nu (N, 6), (N, 6)."""
    return _coriolis_rows(plant, np.ascontiguousarray(nu.T)).T


def kinetic_energy(M: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """T = 1/2 nu^T M nu for M (N, 6, 6) and nu (N, 6), (N,)."""
    return 0.5 * np.einsum("ni,nij,nj->n", nu, M, nu)
