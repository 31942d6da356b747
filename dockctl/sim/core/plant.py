"""Truth plant: HOME-I 6-DOF dynamics in relative-velocity form (model.md sec. 2), RK4 step.

State x = [eta, nu_r] (12,): eta = [x, y, z, phi, theta, psi] (NED, ZYX Euler angles),
nu_r = [u_r, v_r, w, p, q, r] relative to the water, in the body frame. c is the case's
constants record (core.layout.CONSTANTS): M, M_inv, D, Dq, zg_W; v_c the current at the vehicle
(NED), held over a step (model.md sec. 2.1).
"""

from __future__ import annotations

import math

import numpy as np

from dockctl.sim.core.jit import njit


@njit
def _row_dot(A: np.ndarray, i: int, x: np.ndarray) -> float:
    """(A x)_i."""
    acc = 0.0
    for j in range(x.shape[0]):
        acc += A[i, j] * x[j]
    return acc


@njit
def coriolis(M: np.ndarray, nu: np.ndarray, out: np.ndarray) -> None:
    """out = C(nu) nu of the total mass matrix, Fossen's skew-symmetric form.

    a1 = M11 n1 + M12 n2, a2 = M21 n1 + M22 n2;  C(nu) nu = [n2 x a1 ; n1 x a1 + n2 x a2].
    """
    u, v, w, p, q, r = nu[0], nu[1], nu[2], nu[3], nu[4], nu[5]
    a1u, a1v, a1w = _row_dot(M, 0, nu), _row_dot(M, 1, nu), _row_dot(M, 2, nu)
    a2p, a2q, a2r = _row_dot(M, 3, nu), _row_dot(M, 4, nu), _row_dot(M, 5, nu)
    out[0] = q * a1w - r * a1v
    out[1] = r * a1u - p * a1w
    out[2] = p * a1v - q * a1u
    out[3] = v * a1w - w * a1v + q * a2r - r * a2q
    out[4] = w * a1u - u * a1w + r * a2p - p * a2r
    out[5] = u * a1v - v * a1u + p * a2q - q * a2p


@njit
def rhs(x: np.ndarray, tau: np.ndarray, v_c: np.ndarray, c, out: np.ndarray) -> None:
    """out = x_dot for state x and applied tau (6,):

    eta_dot = J(eta) (nu_r + nu_c);  M nu_r_dot + C(nu_r) nu_r + D(nu_r) nu_r + g(eta) = tau,
    D(nu_r) = D + D_q |nu_r|.
    """
    cf, sf = math.cos(x[3]), math.sin(x[3])
    ct, st = math.cos(x[4]), math.sin(x[4])
    cp, sp = math.cos(x[5]), math.sin(x[5])
    u, v, w, p, q, r = x[6], x[7], x[8], x[9], x[10], x[11]
    # the position rate is R nu_r[:3] + v_c since nu_c = R^T v_c; R = R_z R_y R_x
    vw = sf * v + cf * w
    A, B = ct * u + st * vw, cf * v - sf * w
    out[0] = cp * A - sp * B + v_c[0]
    out[1] = sp * A + cp * B + v_c[1]
    out[2] = ct * vw - st * u + v_c[2]
    sq_cr = sf * q + cf * r
    out[3] = p + sq_cr * (st / ct)
    out[4] = cf * q - sf * r
    out[5] = sq_cr / ct
    nu = x[6:]
    force = out[6:]  # C(nu) nu first, then the force, then M^-1 of it in place
    coriolis(c.M, nu, force)
    for i in range(6):
        force[i] = tau[i] - force[i] - c.D[i] * nu[i]
        if c.Dq[i] != 0.0:  # HOME-I's is zero: its sums stay those without the term
            force[i] -= c.Dq[i] * abs(nu[i]) * nu[i]
    # g(eta) = [0, 0, 0, z_g W cos(theta) sin(phi), z_g W sin(theta), 0]
    force[3] -= c.zg_W * ct * sf
    force[4] -= c.zg_W * st
    f0, f1, f2, f3, f4, f5 = force[0], force[1], force[2], force[3], force[4], force[5]
    Mi = c.M_inv
    for i in range(6):
        out[6 + i] = (
            Mi[i, 0] * f0 + Mi[i, 1] * f1 + Mi[i, 2] * f2
            + Mi[i, 3] * f3 + Mi[i, 4] * f4 + Mi[i, 5] * f5
        )  # fmt: skip


@njit
def rk4_step(
    x: np.ndarray, tau: np.ndarray, v_c: np.ndarray, c, dt: float, ws: np.ndarray, out: np.ndarray
):
    """out = one classical RK4 step from x, tau held over the step (zero-order hold).

    ws (6, 12) is scratch: the four stages, the trial state.
    """
    k1, k2, k3, k4, xt = ws[0], ws[1], ws[2], ws[3], ws[4]
    h2 = 0.5 * dt
    rhs(x, tau, v_c, c, k1)
    for i in range(12):
        xt[i] = x[i] + h2 * k1[i]
    rhs(xt, tau, v_c, c, k2)
    for i in range(12):
        xt[i] = x[i] + h2 * k2[i]
    rhs(xt, tau, v_c, c, k3)
    for i in range(12):
        xt[i] = x[i] + dt * k3[i]
    rhs(xt, tau, v_c, c, k4)
    h6 = dt / 6.0
    for i in range(12):
        out[i] = x[i] + h6 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])


@njit
def kinetic_energy(M: np.ndarray, nu: np.ndarray) -> float:
    """T = 1/2 nu^T M nu."""
    T = 0.0
    for i in range(6):
        T += nu[i] * _row_dot(M, i, nu)
    return 0.5 * T
