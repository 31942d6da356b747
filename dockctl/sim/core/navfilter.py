"""The navigation filter of the filtered mode: sensors at their own rates fused into the state
the controllers are given (model.md sec. 3, extended; the sensors are the scenario's
`navigation` section).

- Rates: the last gyro sample.
- Attitude: the gyro rates integrated through the Euler kinematics between AHRS samples,
  and pulled towards each AHRS sample (a complementary filter). The AHRS heading carries the
  case's constant bias b: the heading in use is this heading less the estimate of b.
- Position, relative velocity, current and heading bias: an extended Kalman filter on
  X = [x, y, z, u_r, v_r, w, v_cx, v_cy, b] whose process model is the vehicle's own reduced
  model with the thrust it applied (sway and surge as in model (12), heave as in (13)
  without its small couplings), a constant current and a constant bias. The DVL measures the
  ground velocity nu_r + R^T v_c in the body frame: against the model's relative velocity
  that is what makes the current observable. A USBL fix is compared with the estimate of the
  time it was taken (kept for NAV_HISTORY steps) and corrects the present state with the
  present gain. The bias turns the body-frame velocities the wrong way into the world frame:
  the track the fixes draw and the one the DVL integrates part at b times the speed, which
  is what makes b observable in transit.

The noise of a step is the NAVIGATION stream's 12 unit normals (sim.navigation), taken in the
order of the state they measure: USBL x, y, depth, AHRS roll, pitch, heading, DVL u, v, w,
gyro p, q, r.
"""

from __future__ import annotations

import math

import numpy as np

from dockctl.sim.core import sea, waves
from dockctl.sim.core.frames import rot_zyx
from dockctl.sim.core.jit import njit
from dockctl.sim.core.layout import AHRS_S, DEPTH, DEPTH_S, DVL, DVL_S, NAV_HISTORY, USBL, USBL_S

ATTITUDE_GAIN = 0.2  # share of an AHRS sample's difference taken at once
COVARIANCE_EVERY = 5  # steps between propagations of P (its dynamics are slow)
Q_POSITION = 1e-4  # process noise of the position [m^2/s]
Q_VELOCITY = 2.5e-3  # of the relative velocity, the model's error [(m/s)^2/s]
Q_BIAS = 1e-8  # of the heading bias, constant but for the model's errors [rad^2/s]
# initial variances of X[2:] (z, u_r, v_r, w, v_cx, v_cy, b); x and y take the first fix's
P0 = (0.01**2, 0.01**2, 0.01**2, 0.01**2, 0.3**2, 0.3**2, 0.05**2)
N_X = 9


@njit
def start(c, s) -> None:
    """The estimate at t = 0: a first USBL fix (not the truth) with its variance, the start
    depth and velocity, no current, no bias, P0."""
    s.nav_X[:6] = (s.first_fix[0], s.first_fix[1], c.x0[2], c.x0[6], c.x0[7], c.x0[8])
    s.nav_X[6:] = 0.0
    s.nav_P[:, :] = 0.0
    s.nav_P[0, 0] = s.nav_P[1, 1] = c.kf_sigma[USBL] ** 2 + 1e-12
    for i in range(2, N_X):
        s.nav_P[i, i] = P0[i - 2]
    s.nav_att[:] = c.x0[3:6]
    s.nav_att[2] += s.heading_bias
    s.nav_rate[:] = c.x0[9:12]
    for j in range(NAV_HISTORY):
        s.nav_hist[j, 0], s.nav_hist[j, 1] = s.first_fix[0], s.first_fix[1]


@njit
def _model(c, X: np.ndarray, R: np.ndarray, r: float, tau_u: float, tau_w: float, tau_v, A):
    """X_dot of the process model, and its Jacobian into A (N_X, N_X). R is of the heading
    less the bias estimate X[8]: d(R nu)/db = (R nu)_1, -(R nu)_0 in x, y. tau_v is R17's
    sway force, commanded (zero for a vehicle that cannot sway)."""
    m_u, m_v, m_w = c.nav_m
    d_u, d_v, d_w = c.nav_d
    u, v, w = X[3], X[4], X[5]
    X_dot = np.zeros(N_X)
    for i in range(3):
        X_dot[i] = R[i, 0] * u + R[i, 1] * v + R[i, 2] * w
        for j in range(3):
            A[i, 3 + j] = R[i, j]
    A[0, 8], A[1, 8] = X_dot[1], -X_dot[0]
    X_dot[0] += X[6]
    X_dot[1] += X[7]
    A[0, 6] = A[1, 7] = 1.0
    X_dot[3] = (tau_u + m_v * v * r - d_u * u) / m_u
    X_dot[4] = (-m_u * u * r - d_v * v) / m_v
    if tau_v != 0.0:
        X_dot[4] += tau_v / m_v
    X_dot[5] = (tau_w - d_w * w) / m_w
    A[3, 3], A[3, 4] = -d_u / m_u, m_v * r / m_u
    A[4, 3], A[4, 4] = -m_u * r / m_v, -d_v / m_v
    A[5, 5] = -d_w / m_w
    q_u, q_v, q_w = c.nav_dq
    if q_u != 0.0 or q_v != 0.0 or q_w != 0.0:  # the file's D_q |nu| nu (HOME-I has none)
        X_dot[3] -= q_u * abs(u) * u / m_u
        X_dot[4] -= q_v * abs(v) * v / m_v
        X_dot[5] -= q_w * abs(w) * w / m_w
        A[3, 3] -= 2.0 * q_u * abs(u) / m_u
        A[4, 4] -= 2.0 * q_v * abs(v) / m_v
        A[5, 5] -= 2.0 * q_w * abs(w) / m_w
    return X_dot


@njit
def _propagate_covariance(P: np.ndarray, A: np.ndarray, h: float, q_current: float) -> None:
    """P = F P F^T + Q h with F = I + A h (the current's random walk q_current, the
    scenario's navigation.current_walk)."""
    F = A * h
    for i in range(N_X):
        F[i, i] += 1.0
    P[:, :] = F @ P @ F.T
    for i, q in ((0, Q_POSITION), (1, Q_POSITION), (2, Q_POSITION)):
        P[i, i] += q * h
    for i in range(3, 6):
        P[i, i] += Q_VELOCITY * h
    P[6, 6] += q_current * h
    P[7, 7] += q_current * h
    P[8, 8] += Q_BIAS * h


@njit
def _update(
    X: np.ndarray, P: np.ndarray, H: np.ndarray, z: float, var: float, predicted: float
) -> None:
    """Kalman update by one scalar measurement z of the predicted value, Jacobian H and
    noise of variance var."""
    PH = P @ H
    S = H @ PH + var
    K = PH / S
    nu = z - predicted
    for i in range(N_X):
        X[i] += K[i] * nu
    P -= np.outer(K, PH)


@njit
def _attitude(c, s, n: np.ndarray) -> None:
    """Gyro rates, and the attitude by integration and the AHRS's pull."""
    x, k = s.x, s.k
    if k % c.gyro_every == 0:
        for i in range(3):
            s.nav_rate[i] = x[9 + i] + c.gyro_sigma * n[9 + i]
    phi, theta = s.nav_att[0], s.nav_att[1]
    p, q, r = s.nav_rate
    sq_cr = math.sin(phi) * q + math.cos(phi) * r
    s.nav_att[0] += c.dt * (p + sq_cr * math.tan(theta))
    s.nav_att[1] += c.dt * (math.cos(phi) * q - math.sin(phi) * r)
    s.nav_att[2] += c.dt * sq_cr / math.cos(theta)
    if k % c.ahrs_every == 0:
        s.samples[AHRS_S] = k * c.dt
        for i in range(3):
            z = x[3 + i] + c.ahrs_sigma[i] * n[3 + i] + (s.heading_bias if i == 2 else 0.0)
            s.samples[AHRS_S + 1 + i] = z
            d = z - s.nav_att[i]
            d = d - 2.0 * math.pi * round(d / (2.0 * math.pi))  # the short way round
            s.nav_att[i] += ATTITUDE_GAIN * d


@njit
def measure(c, s, sig, n: np.ndarray, u: np.ndarray) -> None:
    """This step's estimate into sig.y, from the sensors due at this step (n: their noise,
    u: the uniform draws of their failures, empty without any)."""
    _attitude(c, s, n)
    X, P = s.nav_X, s.nav_P
    R = sig.R_m  # of the estimated attitude less the bias, for the model and the DVL
    rot_zyx(s.nav_att[0], s.nav_att[1], s.nav_att[2] - X[8], R)
    A = np.zeros((N_X, N_X))
    X_dot = _model(c, X, R, s.nav_rate[2], sig.tau_nav[0], sig.tau_nav[1], sig.tau_held[0], A)
    for i in range(N_X):
        X[i] += c.dt * X_dot[i]
    if s.k % COVARIANCE_EVERY == 0:
        _propagate_covariance(P, A, COVARIANCE_EVERY * c.dt, c.nav_q_current)
    k = s.k
    H = np.zeros(N_X)
    if k % c.depth_every == 0 and not lost(c, s, DEPTH, u):
        _depth(c, s, n, u, X, P, H)
    if k % c.dvl_every == 0 and not lost(c, s, DVL, u):
        _dvl(c, s, sig.R_true, R, n, u, X, P, H)
    if k >= c.usbl_delay and (k - c.usbl_delay) % c.usbl_every == 0 and not lost(c, s, USBL, u):
        _usbl(c, s, n, u, X, P, H)
    j = k % NAV_HISTORY
    s.nav_hist[j, 0], s.nav_hist[j, 1] = X[0], X[1]
    y = sig.y
    y[:3] = X[:3]
    y[3:6] = s.nav_att
    y[5] -= X[8]
    y[6:9] = X[3:6]
    y[9:12] = s.nav_rate


@njit
def lost(c, s, sensor: int, u: np.ndarray) -> bool:
    """Whether the sensor's sample of this step never arrives: in one of its outage windows,
    or by its dropout probability (u[3 sensor], this step's draw)."""
    if in_windows(c.drop_windows[sensor], c.n_drop_windows[sensor], s.k * c.dt):
        return True
    return u.shape[0] > 0 and u[3 * sensor] < c.drop_p[sensor]


@njit
def in_windows(windows: np.ndarray, n: int, t: float) -> bool:
    """Whether t is in one of the first n windows [start, end) (n, 2) [s] (a sensor's or the
    camera's outages)."""
    for j in range(n):  # noqa: SIM110 - numba compiles no generator into any()
        if windows[j, 0] <= t < windows[j, 1]:
            return True
    return False


@njit
def outlier(c, sensor: int, u: np.ndarray, out: np.ndarray) -> None:
    """The gross error of this step's sample into out (2 or 3 components, zero for none): of
    outlier_size, in a direction uniform on the circle (USBL) or sphere (DVL), or of either
    sign (depth), drawn from u[3 sensor + 1], u[3 sensor + 2] and, for the DVL, u[9]."""
    out[:] = 0.0
    if u.shape[0] == 0 or u[3 * sensor + 1] >= c.outlier_p[sensor]:
        return
    size, a = c.outlier_size[sensor], 2.0 * math.pi * u[3 * sensor + 2]
    if sensor == DEPTH:
        out[0] = size if u[3 * sensor + 2] < 0.5 else -size
    elif sensor == USBL:
        out[0], out[1] = size * math.cos(a), size * math.sin(a)
    else:
        cz = 2.0 * u[9] - 1.0
        sz = math.sqrt(1.0 - cz * cz)
        out[0], out[1], out[2] = size * sz * math.cos(a), size * sz * math.sin(a), size * cz


@njit
def gated(P: np.ndarray, Hs: np.ndarray, nu: np.ndarray, var: float, gate: float) -> bool:
    """Whether a sample's innovation nu (m,) with Jacobian rows Hs (m, N_X) fails the
    chi-square test nu^T S^-1 nu > gate, S = Hs P Hs^T + var I."""
    if gate == math.inf:
        return False
    S = Hs @ P @ Hs.T
    for i in range(S.shape[0]):
        S[i, i] += var
    return nu @ np.linalg.solve(S, nu) > gate


@njit
def _depth(c, s, n, u, X, P, H) -> None:
    err = np.zeros(1)
    outlier(c, DEPTH, u, err)
    z = s.x[2] + c.depth_sigma * n[2] + err[0]
    if c.wave_n:  # a depth sensor reads pressure: the waves' dynamic pressure too (W4)
        z += waves.pressure_head(c, s)
    s.samples[DEPTH_S], s.samples[DEPTH_S + 1] = s.k * c.dt, z
    var = c.kf_sigma[DEPTH] ** 2 + 1e-12
    H[2] = 1.0
    ok = not gated(P, H.reshape(1, N_X), np.array([z - X[2]]), var, c.gate[DEPTH])
    s.samples[DEPTH_S + 2] = 1.0 if ok else 0.0
    if ok:
        _update(X, P, H, z, var, X[2])
    H[2] = 0.0


@njit
def _dvl(c, s, R_true, R, n, u, X, P, H) -> None:
    """Ground velocity in the body frame, nu_r + R^T v_c, one axis at a time (its
    derivative in b through R: d(R^T v_c)_i / db = R[1, i] v_cx - R[0, i] v_cy), the three
    gated together."""
    s.samples[DVL_S] = s.k * c.dt
    err = np.zeros(3)
    outlier(c, DVL, u, err)
    Hs, nu, z = np.zeros((3, N_X)), np.zeros(3), np.zeros(3)
    for i in range(3):
        z[i] = sea.ground_velocity(c, s, R_true, i) + c.dvl_sigma * n[6 + i] + err[i]
        s.samples[DVL_S + 1 + i] = z[i]
        Hs[i, 3 + i], Hs[i, 6], Hs[i, 7] = 1.0, R[0, i], R[1, i]
        Hs[i, 8] = R[1, i] * X[6] - R[0, i] * X[7]
        nu[i] = z[i] - (X[3 + i] + R[0, i] * X[6] + R[1, i] * X[7])
    var = c.kf_sigma[DVL] ** 2 + 1e-12
    ok = not gated(P, Hs, nu, var, c.gate[DVL])
    s.samples[DVL_S + 4] = 1.0 if ok else 0.0
    if not ok:
        return
    for i in range(3):  # sequential updates, each with the estimate the last one left
        H[:] = 0.0
        H[3 + i], H[6], H[7] = 1.0, R[0, i], R[1, i]
        H[8] = R[1, i] * X[6] - R[0, i] * X[7]
        predicted = X[3 + i] + R[0, i] * X[6] + R[1, i] * X[7]
        _update(X, P, H, z[i], var, predicted)
    H[:] = 0.0


@njit
def _usbl(c, s, n, u, X, P, H) -> None:
    """A fix of the position usbl_delay steps ago: its innovation against the estimate of
    that time corrects the present state (the error moves little over the latency); x and
    y gated together."""
    then = (s.k - c.usbl_delay) % NAV_HISTORY
    fix_x = s.nav_hist[then, 0], s.nav_hist[then, 1]
    s.samples[USBL_S], s.samples[USBL_S + 3] = s.k * c.dt, c.usbl_delay * c.dt
    err = np.zeros(2)
    outlier(c, USBL, u, err)
    z, nu, Hs = np.zeros(2), np.zeros(2), np.zeros((2, N_X))
    for i in range(2):
        z[i] = _position_then(c, s, i) + c.usbl_sigma * n[i] + err[i]
        s.samples[USBL_S + 1 + i] = z[i]
        Hs[i, i] = 1.0
        nu[i] = z[i] - fix_x[i]  # (z + the estimate's motion since) - X
    var = c.kf_sigma[USBL] ** 2 + 1e-12
    ok = not gated(P, Hs, nu, var, c.gate[USBL])
    s.samples[USBL_S + 4] = 1.0 if ok else 0.0
    if not ok:
        return
    for i in range(2):
        H[:] = 0.0
        H[i] = 1.0
        shift = X[i] - fix_x[i]  # the estimate's motion since the fix was taken
        _update(X, P, H, z[i] + shift, var, X[i])
    H[:] = 0.0


@njit
def _position_then(c, s, i: int) -> float:
    """The true horizontal position usbl_delay steps ago (kept by phases.measure)."""
    return s.true_hist[(s.k - c.usbl_delay) % NAV_HISTORY, i]
