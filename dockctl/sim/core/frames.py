"""Rotations and angle helpers (model.md sec. 1)."""

from __future__ import annotations

import math

import numpy as np

from dockctl.sim.core.jit import njit


@njit
def wrap(a: float) -> float:
    """Map an angle to (-pi, pi]."""
    return math.pi - (math.pi - a) % (2.0 * math.pi)


@njit
def rot_zyx(phi: float, theta: float, psi: float, R: np.ndarray) -> None:
    """R = R_zyx(phi, theta, psi), body -> NED, into R (3, 3)."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    R[0, 0] = cp * ct
    R[0, 1] = -sp * cf + cp * st * sf
    R[0, 2] = sp * sf + cp * cf * st
    R[1, 0] = sp * ct
    R[1, 1] = cp * cf + sf * st * sp
    R[1, 2] = -cp * sf + st * sp * cf
    R[2, 0] = -st
    R[2, 1] = ct * sf
    R[2, 2] = ct * cf
