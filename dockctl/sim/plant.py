"""Truth plant: HOME-I 6-DOF dynamics in relative-velocity form (model.md sec. 2), RK4 step.

State x = [eta, nu_r] of shape (N, 12): eta = [x, y, z, phi, theta, psi] (NED, ZYX Euler),
nu_r = [u_r, v_r, w, p, q, r] relative to the water, in the body frame. Inside, the right-hand
side works on component rows (12, N), contiguous per component, which is what makes a batched
step cheap; the public functions keep the case axis first.
"""

from __future__ import annotations

import numpy as np

from dockctl.vehicle import Plant, mass_solve, mass_times

# Rows of nu and of a = M nu whose products make Fossen's C(nu) nu = [n2 x a1 ; n1 x a1 + n2 x a2]
# with n1, n2 (a1, a2) the linear and angular halves: cross(x, y)_i = x_i+1 y_i+2 - x_i+2 y_i+1.
# The nine rows are n2 x a1, n1 x a1, n2 x a2, each as cross(x, y) = x[I1] y[I2] - x[I2] y[I1].
_X1, _Y2 = np.array([4, 5, 3, 1, 2, 0, 4, 5, 3]), np.array([2, 0, 1, 2, 0, 1, 5, 3, 4])
_X2, _Y1 = np.array([5, 3, 4, 2, 0, 1, 5, 3, 4]), np.array([1, 2, 0, 1, 2, 0, 4, 5, 3])


def _coriolis_rows(plant: Plant, nu: np.ndarray) -> np.ndarray:
    """C(nu) nu of the total mass matrix in rows (6, N), Fossen's skew-symmetric form.

    a1 = M11 n1 + M12 n2, a2 = M21 n1 + M22 n2;  C(nu) nu = [n2 x a1 ; n1 x a1 + n2 x a2].
    """
    a = mass_times(plant, nu)
    c = nu.take(_X1, axis=0) * a.take(_Y2, axis=0) - nu.take(_X2, axis=0) * a.take(_Y1, axis=0)
    return np.concatenate([c[:3], c[3:6] + c[6:]])


def _rhs_rows(s: np.ndarray, tau: np.ndarray, plant: Plant, v_c: np.ndarray) -> np.ndarray:
    """x_dot in rows (12, N) for state rows s (12, N), tau rows (6, N), current rows (3, N)."""
    (cf, ct, cp), (sf, st, sp) = np.cos(s[3:6]), np.sin(s[3:6])
    u, v, w, p, q, r = s[6:]
    out = np.empty_like(s)
    # eta_dot = J(eta)(nu_r + nu_c); the position rate is R nu_r[:3] + v_c_n since nu_c = R^T v_c_n
    # R nu_r[:3] = R_z(psi) R_y(theta) R_x(phi) nu_r[:3], applied one rotation at a time
    vw = sf * v + cf * w
    A, B = ct * u + st * vw, cf * v - sf * w
    out[0] = cp * A - sp * B
    out[1] = sp * A + cp * B
    out[2] = ct * vw - st * u
    out[:3] += v_c
    sq_cr = sf * q + cf * r
    out[3] = p + sq_cr * (st / ct)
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
    h = np.asarray(dt, float)  # (N,) or a scalar; broadcasts over the component rows
    h2 = 0.5 * h
    k1 = _rhs_rows(s, tr, plant, vc)
    k2 = _rhs_rows(s + h2 * k1, tr, plant, vc)
    k3 = _rhs_rows(s + h2 * k2, tr, plant, vc)
    k4 = _rhs_rows(s + h * k3, tr, plant, vc)
    return (s + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)).T


def coriolis(plant: Plant, nu: np.ndarray) -> np.ndarray:
    """C(nu) nu for velocities nu (N, 6), (N, 6)."""
    return _coriolis_rows(plant, np.ascontiguousarray(nu.T)).T


def kinetic_energy(M: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """T = 1/2 nu^T M nu for M (N, 6, 6) and nu (N, 6), (N,)."""
    return 0.5 * np.einsum("ni,nij,nj->n", nu, M, nu)
