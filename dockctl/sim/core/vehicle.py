"""What the core needs of the vehicle beside its data file (campaign.vehicle, model.md sec. 2):
the actuated axes and the reduced models' parameters (12), (13) of a mass and damping matrix.

The matrices are the *true* values the plant uses; controllers only ever see their own
estimates, or the nominal vehicle's.
"""

from __future__ import annotations

import numpy as np

ACTUATORS = ("tau_u", "tau_w", "tau_p", "tau_r")
ACTUATED_DOF = (0, 2, 3, 5)  # surge, heave, roll, yaw


def true_predock_theta(M: np.ndarray, D: np.ndarray) -> np.ndarray:
    """theta = [m_u, m_v, d_u, m_r, m_uv, d_r] of reduced model (12), (..., 6)."""
    m_u, m_v, m_r = M[..., 0, 0], M[..., 1, 1], M[..., 5, 5]
    return stacked(m_u, m_v, D[..., 0], m_r, m_u - m_v, D[..., 5])


def true_docking_theta(M: np.ndarray, D: np.ndarray) -> np.ndarray:
    """theta_v = [m_u, d_u, m_p, m_vw, d_p, m_w, m_v, d_w] of reduced model (13), (..., 8)."""
    m_v, m_w = M[..., 1, 1], M[..., 2, 2]
    theta_v = [M[..., 0, 0], D[..., 0], M[..., 3, 3], m_v - m_w, D[..., 3], m_w, m_v, D[..., 2]]
    return stacked(*theta_v)


def stacked(*values) -> np.ndarray:
    """Numbers, or arrays of them (one a case), as the last axis of one array: one matrix's
    parameters or each of a stack's, one record's field or every case's (sim.parts)."""
    return np.stack(np.broadcast_arrays(*values), axis=-1)
