"""A case's sea (model.md sec. 2.3): its components drawn from the case's seed (the WAVES
stream, sim.navigation) for the compiled core (sim.core.waves) to sum.

The JONSWAP spectrum (W1) is cut to the band [BAND[0], BAND[1]] omega_p in n bins of equal
width, one component a bin at a frequency drawn uniformly in it, with the amplitude of its
bin's energy, a direction drawn from the cos-2s spreading and a phase drawn uniformly:
drawn frequencies keep the sum from repeating itself, as equally spaced ones would after
2 pi / d_omega.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from dockctl.limits import MAX_WAVES, G
from dockctl.sim.navigation import WAVES

BAND = (0.5, 3.0)  # the components' frequencies, in omega_p: 99% of the height's energy
SIGMA = (0.07, 0.09)  # JONSWAP's peak widths below and above omega_p


def jonswap_shape(omega: np.ndarray, omega_p: float, gamma: float) -> np.ndarray:
    """W1 without its scale: omega^-5 exp(-5/4 (omega_p / omega)^4) gamma^r."""
    sigma = np.where(omega <= omega_p, SIGMA[0], SIGMA[1])
    r = np.exp(-((omega - omega_p) ** 2) / (2.0 * sigma**2 * omega_p**2))
    return omega**-5.0 * np.exp(-1.25 * (omega_p / omega) ** 4) * gamma**r


@functools.lru_cache(maxsize=256)
def _scale(omega_p: float, gamma: float) -> float:
    """1 / m0 of the unscaled shape (the integral over all frequencies)."""
    w = np.linspace(0.2 * omega_p, 20.0 * omega_p, 40001)
    S = jonswap_shape(w, omega_p, gamma)
    return 1.0 / float(np.sum(0.5 * (S[1:] + S[:-1]) * np.diff(w)))


def jonswap(omega: np.ndarray, hs: float, tp: float, gamma: float) -> np.ndarray:
    """W1: the JONSWAP spectrum S(omega) [m^2 s] of significant height hs = 4 sqrt(m0)."""
    omega_p = 2.0 * math.pi / tp
    return hs**2 / 16.0 * _scale(omega_p, gamma) * jonswap_shape(omega, omega_p, gamma)


def wavenumber(omega: np.ndarray, h: float) -> np.ndarray:
    """W2: k of omega^2 = g k tanh(k h), by Newton's method from the deep-water k = omega^2
    / g or the shallow-water k = omega / sqrt(g h), whichever is larger (k tanh(k h) is
    concave: Newton's iterates from above fall to the root without overshooting)."""
    omega = np.asarray(omega, dtype=float)
    k = np.maximum(omega**2 / G, omega / math.sqrt(G * h))
    for _ in range(50):
        th = np.tanh(k * h)
        f = G * k * th - omega**2
        df = G * (th + k * h * (1.0 - th**2))
        step = f / df
        k = k - step
        if np.all(np.abs(step) <= 1e-14 * k):
            break
    return k


@functools.lru_cache(maxsize=64)
def _spreading_cdf(s: float) -> tuple[np.ndarray, np.ndarray]:
    """The cos-2s spreading's CDF on a grid of directions from the mean, [-pi, pi]."""
    theta = np.linspace(-math.pi, math.pi, 4001)
    d = np.cos(0.5 * theta) ** (2.0 * s)
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (d[1:] + d[:-1]) * np.diff(theta))])
    return theta, cdf / cdf[-1]


def components(c: np.void, seed: int) -> np.ndarray:
    """The case's components as the core's s.wave rows (sim.core.waves): omega, k, a,
    cos and sin of the direction, phase, exp(-2 k h); zeros past c['wave_n']."""
    n, h = int(c["wave_n"]), float(c["wave_h"])
    hs, tp, gamma, direction, s = (float(v) for v in c["wave_sea"])
    out = np.zeros((7, MAX_WAVES))
    if n == 0:
        return out
    draw = np.random.default_rng([seed, WAVES, 0]).random((3, n))
    omega_p = 2.0 * math.pi / tp
    lo, hi = BAND[0] * omega_p, BAND[1] * omega_p
    d_omega = (hi - lo) / n
    omega = lo + (np.arange(n) + draw[0]) * d_omega
    theta = direction + np.interp(draw[1], *_spreading_cdf(s)[::-1])
    k = wavenumber(omega, h)
    out[:, :n] = (
        omega,
        k,
        np.sqrt(2.0 * jonswap(omega, hs, tp, gamma) * d_omega),
        np.cos(theta),
        np.sin(theta),
        2.0 * math.pi * draw[2],
        np.exp(-2.0 * k * h),
    )
    return out
