"""The sea: the current at the vehicle (model.md sec. 2.1), and the waves' flow added to it
(sec. 2.3, core.waves).

A mean speed and direction (with a step of the mean at a time, a gust), a first-order
Gauss-Markov (Ornstein-Uhlenbeck) deviation from it discretised exactly,

    d[k+1] = exp(-dt / tau) d[k] + sigma sqrt(1 - exp(-2 dt / tau)) xi[k],

started from its stationary distribution, the speed kept non-negative, and a power-law
profile with the height h above the seabed, V (h / h_ref)^exponent, h the height above the
platform's surface plus the platform's (where the vehicle's centre stands at touchdown). xi
is the CURRENT noise stream's (sim.navigation). c is the case's constants record, s its
state.
"""

from __future__ import annotations

import math

import numpy as np

from dockctl.sim.core import waves
from dockctl.sim.core.jit import njit


@njit
def start(c, s) -> None:
    """The current at the vehicle at t = 0 (s.cur_dev holds the deviation's first draw, of
    the stationary distribution: sim.navigation.Noise.current_start)."""
    s.v_c[:] = c.v_c_n
    if c.cur_varies:
        current_at_vehicle(c, s)


@njit
def advance(c, s, xi: np.ndarray) -> None:
    """The deviation of this step (from the last one's by xi, two unit normals, or none when
    the process has no noise), the current at the vehicle over the step and the waves'
    velocity added to it (sec. 2.3)."""
    if c.cur_varies:
        if s.k > 0 and xi.shape[0]:
            a = math.exp(-c.dt / c.cur_tau)
            b = math.sqrt(1.0 - a * a)
            for i in range(2):
                s.cur_dev[i] = a * s.cur_dev[i] + c.cur_sigma[i] * b * xi[i]
        current_at_vehicle(c, s)
    elif c.wave_n:
        s.v_c[:] = c.v_c_n
    if c.wave_n:  # else v_c stays the current alone, bit for bit
        waves.add_to_current(c, s)


@njit
def ground_velocity(c, s, R, i: int) -> float:
    """Axis i of the ground velocity in the body frame, nu_r + R^T v_c (R the true attitude's
    rotation): what a DVL's bottom lock sees. The vertical flow only where there are waves,
    so that the current alone keeps its bits."""
    v = s.x[6 + i] + R[0, i] * s.v_c[0] + R[1, i] * s.v_c[1]
    if c.wave_n:
        v += R[2, i] * s.v_c[2]
    return v


@njit
def current_at_vehicle(c, s) -> None:
    """v_c (NED) of the mean, its step, the deviation and the profile at the vehicle's
    height above the seabed (the platform lies on it)."""
    V, psi = c.cur_mean[0], c.cur_mean[1]
    if s.k * c.dt >= c.cur_step_t:
        V, psi = V + c.cur_step[0], psi + c.cur_step[1]
    V = max(V + s.cur_dev[0], 0.0)
    psi += s.cur_dev[1]
    if c.cur_exponent > 0.0:
        h = max(c.platform[2] - s.x[2], 0.0) + c.cur_h[1]
        V *= (h / c.cur_h[0]) ** c.cur_exponent
    s.v_c[0], s.v_c[1], s.v_c[2] = V * math.cos(psi), V * math.sin(psi), 0.0
