"""HOME-I parameters (model.md sec. 2, paper Table 1) and the matrices derived from them.

These are the *true* values the plant uses; controllers only ever see their own estimates.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

G = 9.81  # gravity [m/s^2]
MASS = 15.0  # m [kg]
Z_G = 0.04  # centre of gravity below the CO [m]
M_ZG = MASS * Z_G  # m z_g, known to the step-2 controller [kg m]

M_RB11 = np.diag([15.0, 15.0, 15.0])
M_RB22 = np.diag([0.7, 0.55, 0.5])
M_RB12 = np.array([[0.0, 0.6, 0.0], [-0.6, 0.0, 0.0], [0.0, 0.0, 0.0]])  # = -m S(r_g)
M_A11 = np.array([[6.0, 0.1, 0.0], [0.1, 18.0, 0.0], [0.0, 0.0, 14.0]])
M_A22 = np.array([[0.2, 0.0, 0.01], [0.0, 0.5, 0.0], [0.01, 0.0, 0.5]])
M_A12 = np.array([[0.0, 0.05, 0.0], [0.05, 0.0, 0.01], [0.0, 0.01, 0.0]])
D_DIAG = np.array([8.0, 20.0, 30.0, 1.5, 2.8, 3.0])

TAU_MAX = np.array([60.0, 60.0, 10.0, 10.0])  # |tau_u|, |tau_w|, |tau_p|, |tau_r| bounds
ACTUATORS = ("tau_u", "tau_w", "tau_p", "tau_r")
ACTUATED_DOF = np.array([0, 2, 3, 5])  # surge, heave, roll, yaw


def rigid_body_mass(mass_error: float = 0.0) -> np.ndarray:
    """M_RB (6, 6); a mass dispersion scales mass, inertia and m r_g together."""
    return (1.0 + mass_error) * np.block([[M_RB11, M_RB12], [M_RB12.T, M_RB22]])


def added_mass(added_mass_error: float = 0.0) -> np.ndarray:
    """M_A (6, 6)."""
    return (1.0 + added_mass_error) * np.block([[M_A11, M_A12], [M_A12.T, M_A22]])


class Plant(NamedTuple):
    """Batched truth-model constants; leading axis is the case.

    A case's total mass is M = a M_RB + b M_A with a = 1 + mass_error, b = 1 + added_mass_error.
    M_RB and M_A are diagonalised together (V^T M_RB V = I, V^T M_A V = diag(lam)), so
    M^-1 = V diag(1 / (a + b lam)) V^T: every case of a batch, dispersed or not, is then
    served by the same two BLAS products.
    """

    M: np.ndarray  # (N, 6, 6) total mass M_RB + M_A
    D: np.ndarray  # (N, 6) diagonal linear damping
    zg_W: np.ndarray  # (N,) z_g W, restoring moment scale [N m]
    a: np.ndarray  # (N,) scale of M_RB
    b: np.ndarray  # (N,) scale of M_A
    den: np.ndarray  # (6, N) a + b lam
    inv_den: np.ndarray  # (6, N) 1 / (a + b lam)
    D_rows: np.ndarray  # (6, N)


M_RB_NOMINAL = rigid_body_mass()
M_A_NOMINAL = added_mass()


def _joint_eigenvectors(A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(lam, V) with A V = B V diag(lam) and V^T B V = I, for symmetric A and SPD B."""
    L_inv = np.linalg.inv(np.linalg.cholesky(B))
    lam, U = np.linalg.eigh(L_inv @ A @ L_inv.T)
    return lam, L_inv.T @ U


_LAM, _V = _joint_eigenvectors(M_A_NOMINAL, M_RB_NOMINAL)
_V_INV = np.linalg.inv(_V)


def mass_times(plant: Plant, nu: np.ndarray) -> np.ndarray:
    """M nu for velocity rows nu (6, N): V^-T diag(a + b lam) V^-1 nu."""
    return _V_INV.T @ ((_V_INV @ nu) * plant.den)


def mass_solve(plant: Plant, f: np.ndarray) -> np.ndarray:
    """M^-1 f for force rows f (6, N)."""
    return _V @ ((_V.T @ f) * plant.inv_den)


def plant_params(
    mass_error: np.ndarray, added_mass_error: np.ndarray, damping_error: np.ndarray
) -> Plant:
    """Truth model for a batch of (possibly dispersed) vehicles."""
    a = 1.0 + np.asarray(mass_error, float)
    b = 1.0 + np.asarray(added_mass_error, float)
    de = np.asarray(damping_error, float)
    M = a[:, None, None] * M_RB_NOMINAL + b[:, None, None] * M_A_NOMINAL
    D = (1.0 + de)[:, None] * D_DIAG
    return Plant(
        M=M,
        D=D,
        zg_W=Z_G * a * MASS * G,
        a=a,
        b=b,
        den=(den := a[None, :] + b[None, :] * _LAM[:, None]),
        inv_den=1.0 / den,
        D_rows=np.ascontiguousarray(D.T),
    )


def take_plant(plant: Plant, idx: np.ndarray) -> Plant:
    """The truth models of the cases idx of a batch."""
    return Plant(
        M=plant.M[idx],
        D=plant.D[idx],
        zg_W=plant.zg_W[idx],
        a=plant.a[idx],
        b=plant.b[idx],
        den=plant.den[:, idx],
        inv_den=plant.inv_den[:, idx],
        D_rows=plant.D_rows[:, idx],
    )


def true_predock_theta(plant: Plant) -> np.ndarray:
    """theta = [m_u, m_v, d_u, m_r, m_uv, d_r] of reduced model (12), (N, 6)."""
    m_u, m_v, m_r = plant.M[:, 0, 0], plant.M[:, 1, 1], plant.M[:, 5, 5]
    return np.stack([m_u, m_v, plant.D[:, 0], m_r, m_u - m_v, plant.D[:, 5]], axis=1)


def true_docking_theta(plant: Plant) -> np.ndarray:
    """theta_v = [m_u, d_u, m_p, m_vw, d_p, m_w, m_v, d_w] of reduced model (13), (N, 8)."""
    M, D = plant.M, plant.D
    m_v, m_w = M[:, 1, 1], M[:, 2, 2]
    return np.stack(
        [M[:, 0, 0], D[:, 0], M[:, 3, 3], m_v - m_w, D[:, 3], m_w, m_v, D[:, 2]], axis=1
    )
