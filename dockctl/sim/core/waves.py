"""The waves at the vehicle (model.md sec. 2.3): linear (Airy) kinematics of a sum of
components in water of depth h, evaluated exactly every c.wave_every steps and carried
between by their rates (a first-order hold), and the moment the water's acceleration
leaves on a vehicle whose centre of gravity is not its centre of buoyancy (W5).

Component i (s.wave's columns): frequency omega, wavenumber k (omega^2 = g k tanh(k h)),
amplitude a, direction (cos, sin) it travels towards, phase phi, G = exp(-2 k h). At depth
z (NED, down) and phase psi = k (x cos + y sin) - omega t + phi:

    u_h = a omega Fc cos psi     w = -a omega Fs sin psi     p / (rho g) = a Fp cos psi
    Fc = cosh(k (h - z)) / sinh(k h),  Fs = sinh(k (h - z)) / sinh(k h),
    Fp = cosh(k (h - z)) / cosh(k h)

written with E = exp(-k z) and G / E = exp(-k (2 h - z)), which neither overflows in deep
water nor loses the seabed's reflection in shallow.
"""

from __future__ import annotations

import math

from dockctl.limits import G
from dockctl.sim.core.jit import njit

OMEGA, K, A, COS, SIN, PHI, G2 = 0, 1, 2, 3, 4, 5, 6  # rows of s.wave
# s.wave_now: velocity (3), acceleration (3), pressure head, its rate, the time evaluated
U_NOW, A_NOW, P_NOW, T_NOW = 0, 3, 6, 8


@njit
def evaluate(c, s, t: float) -> None:
    """s.wave_now: the water's velocity and acceleration (NED) and the pressure head of the
    waves at the vehicle's position at time t (W2, W4)."""
    w, now = s.wave, s.wave_now
    now[:8] = 0.0
    z = min(max(s.x[2], 0.0), c.wave_h)  # the kinematics hold between surface and seabed
    x, y = s.x[0], s.x[1]
    for i in range(c.wave_n):
        k, om, a = w[K, i], w[OMEGA, i], w[A, i]
        psi = k * (x * w[COS, i] + y * w[SIN, i]) - om * t + w[PHI, i]
        cp, sp = math.cos(psi), math.sin(psi)
        E, Er = math.exp(-k * z), math.exp(-k * (2.0 * c.wave_h - z))
        fc, fs = (E + Er) / (1.0 - w[G2, i]), (E - Er) / (1.0 - w[G2, i])
        fp = (E + Er) / (1.0 + w[G2, i])
        ah, aw = a * om * fc, a * om * fs
        now[U_NOW] += ah * cp * w[COS, i]
        now[U_NOW + 1] += ah * cp * w[SIN, i]
        now[U_NOW + 2] -= aw * sp
        now[A_NOW] += om * ah * sp * w[COS, i]
        now[A_NOW + 1] += om * ah * sp * w[SIN, i]
        now[A_NOW + 2] += om * aw * cp
        now[P_NOW] += a * fp * cp
        now[P_NOW + 1] += a * om * fp * sp
    now[T_NOW] = t


@njit
def add_to_current(c, s) -> None:
    """The waves' velocity at the vehicle over this step added to s.v_c (W3): evaluated
    every c.wave_every steps, carried between by the acceleration."""
    t = s.k * c.dt
    if s.k % c.wave_every == 0:
        evaluate(c, s, t)
    now = s.wave_now
    held = t - now[T_NOW]
    for j in range(3):
        s.v_c[j] += now[U_NOW + j] + now[A_NOW + j] * held


@njit
def pressure_head(c, s) -> float:
    """The waves' dynamic pressure at the vehicle as metres of water (W4): what a depth
    sensor adds to the depth."""
    now = s.wave_now
    return now[P_NOW] + now[P_NOW + 1] * (s.k * c.dt - now[T_NOW])


@njit
def froude_krylov_moment(c, s, R, tau6) -> None:
    """W5: the water's acceleration a (NED) moves the displaced water's mass at the centre
    of buoyancy and the vehicle's at its centre of gravity, r_g = (0, 0, z_g) below it: in
    the relative-velocity form the difference is the moment -m r_g x R^T a."""
    m_zg = c.zg_W / G
    a = s.wave_now[A_NOW : A_NOW + 3]
    a_x = R[0, 0] * a[0] + R[1, 0] * a[1] + R[2, 0] * a[2]
    a_y = R[0, 1] * a[0] + R[1, 1] * a[1] + R[2, 1] * a[2]
    tau6[3] += m_zg * a_y
    tau6[4] -= m_zg * a_x
