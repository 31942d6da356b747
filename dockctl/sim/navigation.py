"""Measurement noise (model.md secs. 3 and 6), by (case seed, stream, chunk of steps).

Chunk j of a stream holds steps j NOISE_CHUNK to (j + 1) NOISE_CHUNK - 1 and comes from its own
generator seeded by (case seed, stream, j): a step's noise depends only on the case's seed and
the step index, and a chunk is drawn only when the case needs it, and only as far as it needs
it (its first `rows` steps: a generator fills an array in order, so that a chunk's first rows
are the same numbers however many follow; a mission of 20 steps draws 20, not NOISE_CHUNK).

Streams: NAVIGATION (12 unit normals a step: white noise, or the sensors of the filtered mode),
PIXELS (two a pattern point, scaled by the pixel noise), BIAS (the AHRS heading bias, one draw
a case), FIRST_FIX (the filter's first USBL fix), CURRENT (two a step, the current's Gauss-
Markov process, sim.core.sea), CURRENT_START (its first deviation), FAILS (N_FAILS uniform draws a
step, the sensors' dropouts and outliers, sim.core.navfilter), CAMERA_FAILS (1 + PMAX a step: the
frame's loss and each point's hiding or detection, sim.core.camera), OCCLUSION (which points a fixed
occlusion hides, one draw a case) and CAMERA_OUTLIERS (2 PMAX a step: each point's being an
outlier and its direction) and WAVES (the sea's components, one draw a case, sim.waves): a
stream's draws do not depend on the others'.
"""

from __future__ import annotations

import numpy as np

from dockctl.sim.core.layout import (
    N_DRAWS,
    N_FAILS,
    NAV_FILTERED,
    NAV_IDEAL,
    NOISE_CHUNK,
    PMAX,
    POINT_OUTLIER,
)

NAVIGATION, PIXELS, BIAS, FIRST_FIX, CURRENT, CURRENT_START = 0, 1, 2, 3, 4, 5  # streams
FAILS, CAMERA_FAILS, OCCLUSION, CAMERA_OUTLIERS, WAVES = 6, 7, 8, 9, 10


def noise_plans(cs: np.ndarray) -> list[tuple]:
    """Each case's noise plan from its constants (cs, (N,) records, read as arrays): which of
    its streams it draws (Noise's flags) and what its one-off draws scale or shape, one
    tuple a case in Noise's order."""
    cam, mode, P = cs["cam_enabled"].astype(bool), cs["nav_mode"], cs["n_points"]
    # a calibrated fiducial pattern's pixel noise is its calibration's (model.md sec. 6.4)
    sigma_px = np.where(cs["det_calibrated"], cs["det_pixel_noise"], cs["pixel_noise"])
    sigma_px = np.where(cs["cam_rendered"], 0.0, sigma_px)  # a rendered frame has its own
    columns = (
        (mode == NAV_FILTERED) | ((mode != NAV_IDEAL) & (cs["nav_sigma"] > 0).any(axis=-1)),
        np.where(cam, sigma_px, 0.0),
        P,
        cs["cur_varies"].astype(bool) & (cs["cur_sigma"] > 0).any(axis=-1),
        cs["fails_on"].astype(bool),
        cs["cam_fails_on"].astype(bool) & cam,
        (cs["point_outlier_p"] > 0) & cam,
        mode == NAV_FILTERED,
        cs["heading_bias_sigma"],
        cs["usbl_sigma"],
        cs["x0"][:, :2],
        cs["cur_sigma"],
        np.round(cs["occlusion_fraction"] * P).astype(np.int64),  # as Python's round
    )
    return list(zip(*(col.tolist() for col in columns), strict=True))


class Noise:
    """The unit navigation noise and the pixel noise [px] of one case (c: its constants
    record; plan: its noise_plans tuple, where a batch made them at once)."""

    NONE_NAV = np.zeros((0, 12))
    NONE_PIXELS = np.zeros((0, PMAX, 2))

    def __init__(self, c: np.void, seed: int, plan: tuple | None = None):
        self.seed = seed
        (
            self.nav_on,
            self.sigma_px,
            self.P,
            self.current_on,
            self.fails_on,
            self.cam_fails_on,
            self.outliers_on,
            self.filtered,
            self.bias_sigma,
            self.fix_sigma,
            self.start,
            self.cur_sigma,
            self.hidden,
        ) = noise_plans(np.array([c]))[0] if plan is None else plan
        self.any = self.nav_on or self.sigma_px > 0 or self.current_on

    def _draw(self, stream: int, chunk: int, width: int, rows: int) -> np.ndarray:
        rng = np.random.default_rng([self.seed, stream, chunk])
        return rng.standard_normal((rows, width))

    def _uniform(self, stream: int, chunk: int, width: int, rows: int) -> np.ndarray:
        return np.random.default_rng([self.seed, stream, chunk]).random((rows, width))

    def navigation(self, chunk: int, rows: int = NOISE_CHUNK) -> np.ndarray:
        """Unit navigation noise of the chunk's first rows steps (rows, 12), or empty."""
        return self._draw(NAVIGATION, chunk, 12, rows) if self.nav_on else self.NONE_NAV

    def pixels(self, chunk: int, rows: int = NOISE_CHUNK) -> np.ndarray:
        """Pixel noise [px] of the chunk's first rows steps (rows, PMAX, 2), or empty."""
        if self.sigma_px == 0:
            return self.NONE_PIXELS
        out = np.zeros((rows, PMAX, 2))
        draw = self._draw(PIXELS, chunk, 2 * self.P, rows).reshape(rows, self.P, 2)
        out[:, : self.P] = self.sigma_px * draw
        return out

    def current(self, chunk: int, rows: int = NOISE_CHUNK) -> np.ndarray:
        """Unit normals of the current's Gauss-Markov process (rows, 2), or empty."""
        return self._draw(CURRENT, chunk, 2, rows) if self.current_on else self.NONE_NAV

    def fails(self, chunk: int, rows: int = NOISE_CHUNK) -> np.ndarray:
        """Uniform draws in [0, 1) for the failures (rows, N_DRAWS): the sensors' in the
        first N_FAILS columns, the camera's after them (zeros where none can happen, which
        no probability of 0 passes), or empty."""
        if not (self.fails_on or self.cam_fails_on or self.outliers_on):
            return self.NONE_NAV
        out = np.zeros((rows, N_DRAWS))
        if self.fails_on:
            out[:, :N_FAILS] = self._uniform(FAILS, chunk, N_FAILS, rows)
        if self.cam_fails_on:
            width = POINT_OUTLIER - N_FAILS
            out[:, N_FAILS:POINT_OUTLIER] = self._uniform(CAMERA_FAILS, chunk, width, rows)
        if self.outliers_on:
            width = N_DRAWS - POINT_OUTLIER
            out[:, POINT_OUTLIER:] = self._uniform(CAMERA_OUTLIERS, chunk, width, rows)
        return out

    def occluded(self) -> np.ndarray:
        """The points a fixed occlusion hides for the whole case (PMAX,): the first share of
        a permutation of the pattern drawn per case."""
        out = np.zeros(PMAX, dtype=bool)
        if self.hidden:
            order = np.random.default_rng([self.seed, OCCLUSION, 0]).permutation(self.P)
            out[order[: self.hidden]] = True
        return out

    def current_start(self) -> np.ndarray:
        """The process's deviation at t = 0, a draw of its stationary distribution."""
        if not self.current_on:
            return np.zeros(2)
        draw = np.random.default_rng([self.seed, CURRENT_START, 0]).standard_normal(2)
        return np.asarray(self.cur_sigma) * draw

    def heading_bias(self) -> float:
        """The AHRS heading bias of the case [rad]: one draw of N(0, sigma^2), filtered mode."""
        if not self.filtered or self.bias_sigma == 0:
            return 0.0
        return self.bias_sigma * float(
            np.random.default_rng([self.seed, BIAS, 0]).standard_normal()
        )

    def first_fix(self) -> np.ndarray:
        """The USBL fix the navigation filter starts from: the start position with one draw of
        the fix noise, filtered mode (else the start position) [m]."""
        fix = np.array(self.start, dtype=np.float64)
        if self.filtered:
            draw = np.random.default_rng([self.seed, FIRST_FIX, 0]).standard_normal(2)
            fix += self.fix_sigma * draw
        return fix
