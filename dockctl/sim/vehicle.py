"""HOME-I parameters (model.md sec. 2, paper Table 1) and the matrices derived from them.

These are the *true* values the plant uses; controllers only ever see their own estimates.
"""

from __future__ import annotations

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
ACTUATED_DOF = (0, 2, 3, 5)  # surge, heave, roll, yaw


def rigid_body_mass(mass_error: float = 0.0) -> np.ndarray:
    """M_RB (6, 6); a mass dispersion scales mass, inertia and m r_g together."""
    return (1.0 + mass_error) * np.block([[M_RB11, M_RB12], [M_RB12.T, M_RB22]])


def added_mass(added_mass_error: float = 0.0) -> np.ndarray:
    """M_A (6, 6)."""
    return (1.0 + added_mass_error) * np.block([[M_A11, M_A12], [M_A12.T, M_A22]])


def mass_matrix(mass_error: float = 0.0, added_mass_error: float = 0.0) -> np.ndarray:
    """M = M_RB + M_A (6, 6) of a (possibly dispersed) vehicle."""
    return rigid_body_mass(mass_error) + added_mass(added_mass_error)


def damping(damping_error: float = 0.0) -> np.ndarray:
    """Diagonal of the linear damping D (6,)."""
    return (1.0 + damping_error) * D_DIAG


def restoring_scale(mass_error: float = 0.0) -> float:
    """z_g W [N m], the scale of g(eta)'s moments (W = B = m g)."""
    return Z_G * (1.0 + mass_error) * MASS * G


def true_predock_theta(M: np.ndarray, D: np.ndarray) -> np.ndarray:
    """theta = [m_u, m_v, d_u, m_r, m_uv, d_r] of reduced model (12), (6,)."""
    m_u, m_v, m_r = M[0, 0], M[1, 1], M[5, 5]
    return np.array([m_u, m_v, D[0], m_r, m_u - m_v, D[5]])


def true_docking_theta(M: np.ndarray, D: np.ndarray) -> np.ndarray:
    """theta_v = [m_u, d_u, m_p, m_vw, d_p, m_w, m_v, d_w] of reduced model (13), (8,)."""
    m_v, m_w = M[1, 1], M[2, 2]
    return np.array([M[0, 0], D[0], M[3, 3], m_v - m_w, D[3], m_w, m_v, D[2]])
