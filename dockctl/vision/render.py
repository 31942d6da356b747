"""Rendered camera frames (model.md sec. 6.4): the platform's markers seen through water by
the downward camera, as an 8-bit grayscale image.

The board is planar, so its texture maps onto the image by one homography of the true pose
(`board_to_image`). Each pixel's signal is the revised underwater image model of Akkaynak and
Treibitz (2018) with an artificial source, as in Jaffe (1990): the board's reflectance rho
times its illumination A (daylight attenuated over the range r, the lamp's cone, its inverse
square and the two-way path), plus backscatter B (the daylight's veil rising to its value
over r, the lamp's as its two-way path fills): S = rho A + B (`illumination`). Forward
scatter and defocus blur grow with the range, motion blur follows the pattern's image
velocity over the exposure, auto-exposure sets the gain that brings the brightest white to
its level, and the sensor adds shot and read noise before 8-bit quantisation (`expose`).

OpenCV's pixel centres are whole numbers; dockctl's image coordinates put pixel i over
[i, i + 1) (model.md sec. 6), so x_cv = u - 1/2.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import cv2
import numpy as np

# The optical constants a frame is rendered with, as the core's constants carry them (the
# campaign's camera.render fields, then the water's and the board's).
OPTICS = (
    "lamp",
    "lamp_beam_deg",
    "lamp_backscatter",
    "ambient",
    "veiling",
    "backscatter_ratio",
    "forward_scatter_px",
    "aperture_mm",
    "focus_m",
    "exposure_s",
    "full_well_e",
    "read_noise_e",
    "max_gain",
    "target_level",
    "water_c",
    "white",
    "black",
    "seabed",
)
N_OPTICS = len(OPTICS)
TEXTURE_PX = 2048  # the board's finest texture, side [px]
LOW = 8  # the smooth fields (range, illumination) are evaluated on every LOW-th pixel
NOISE_BANK, NOISE_BANK_SEED = 1 << 22, 64  # unit normals a process draws once (16 MiB)


@dataclass(frozen=True)
class Optics:
    lamp: float
    lamp_beam_deg: float
    lamp_backscatter: float
    ambient: float
    veiling: float
    backscatter_ratio: float
    forward_scatter_px: float
    aperture_mm: float
    focus_m: float
    exposure_s: float
    full_well_e: float
    read_noise_e: float
    max_gain: float
    target_level: float
    water_c: float
    white: float
    black: float
    seabed: float

    @classmethod
    def from_array(cls, a: np.ndarray) -> Optics:
        return cls(*(float(v) for v in a[:N_OPTICS]))

    def array(self) -> np.ndarray:
        return np.array([getattr(self, k) for k in OPTICS])


@dataclass(frozen=True)
class Camera:
    width: int
    height: int
    f: float  # focal length [px]; the principal point is the image's centre


def board_texture(table: np.ndarray, family: str, o: Optics, px: int = TEXTURE_PX) -> np.ndarray:
    """The board's reflectance (px, px) float32, columns north, rows east, its centre the
    platform's: white with each marker of table (id, x, y, side) drawn by OpenCV."""
    side = board_side(table)
    tex = np.full((px, px), o.white, np.float32)
    d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, family))
    ppm = px / side
    for mid, x, y, s in table:
        n = int(round(s * ppm))
        img = cv2.aruco.generateImageMarker(d, int(mid), n, borderBits=1)
        c0 = int(round((x - 0.5 * s + 0.5 * side) * ppm))
        r0 = int(round((y - 0.5 * s + 0.5 * side) * ppm))
        tex[r0 : r0 + n, c0 : c0 + n] = np.where(img > 127, o.white, o.black)
    return tex


def board_side(table: np.ndarray) -> float:
    """The texture's side [m]: the markers' extent with a quarter of the largest as margin."""
    reach = np.max(np.abs(table[:, 1:3]) + 0.5 * table[:, 3:4])
    return float(2.0 * reach + 0.5 * np.max(table[:, 3]))


def pyramid(tex: np.ndarray) -> list[np.ndarray]:
    """The texture halved by area (each pixel the mean of the four it covers, so that its
    centre stays where the mapping puts it) until it is small: each level sampled at no more
    than twice its resolution, so that a far board is not aliased."""
    levels = [tex]
    while levels[-1].shape[0] > 64:
        n = levels[-1].shape[0] // 2
        levels.append(cv2.resize(levels[-1], (n, n), interpolation=cv2.INTER_AREA))
    return levels


def board_to_image(cam: Camera, R: np.ndarray, d: np.ndarray, side: float, n: int) -> np.ndarray:
    """The homography from texture pixels (n a side) to OpenCV image coordinates, for the
    camera's rotation R (body to NED) and d = platform centre - camera position (NED):
    [u, v, 1] ~ K R^T (p_x e_1 + p_y e_2 + d) for a board point p."""
    ppm = n / side
    A = np.array(
        [[1 / ppm, 0, 0.5 / ppm - 0.5 * side], [0, 1 / ppm, 0.5 / ppm - 0.5 * side], [0, 0, 1]]
    )
    M = np.array([[1.0, 0, d[0]], [0, 1.0, d[1]], [0, 0, d[2]]])
    K = np.array([[cam.f, 0, 0.5 * cam.width - 0.5], [0, cam.f, 0.5 * cam.height - 0.5], [0, 0, 1]])
    return K @ R.T @ M @ A


@functools.lru_cache(maxsize=8)
def _rays(cam: Camera) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """U, V (the rays' x and y for a unit z, camera frame) and their norms on every LOW-th
    pixel: the camera's, made once."""
    u = (np.arange(0, cam.width, LOW) + 0.5 - 0.5 * cam.width) / cam.f
    v = (np.arange(0, cam.height, LOW) + 0.5 - 0.5 * cam.height) / cam.f
    U, V = np.meshgrid(u, v)
    return U, V, np.sqrt(U * U + V * V + 1.0)


@functools.lru_cache(maxsize=8)
def _cone(cam: Camera, beam_deg: float) -> np.ndarray:
    """The lamp's cos^k(alpha) on every LOW-th pixel, k = ln(1/2) / ln cos(beam)."""
    k = math.log(0.5) / math.log(math.cos(math.radians(beam_deg)))
    return (1.0 / _rays(cam)[2]) ** k


def illumination(cam: Camera, o: Optics, R: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """A and B (sec. 6.4) on every LOW-th pixel, for a camera h above the board's plane:
    each pixel's ray meets the plane at range r, at an angle alpha off the lamp's axis (the
    camera's) and an incidence cos_i."""
    U, V, norm = _rays(cam)
    down = R[2, 0] * U + R[2, 1] * V + R[2, 2]  # the ray's NED z for a unit camera z
    hits = down > 1e-3
    r = np.where(hits, h * norm / np.where(hits, down, 1.0), np.inf)
    cos_i = np.where(hits, down / norm, 0.0)
    cone = _cone(cam, o.lamp_beam_deg)
    c = o.water_c
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        direct = o.ambient * np.exp(-c * r) + o.lamp * cone * cos_i / (r * r) * np.exp(-2 * c * r)
        veil = o.veiling * (1 - np.exp(-c * o.backscatter_ratio * r))
        veil += o.lamp_backscatter * cone * (1 - np.exp(-2 * c * r))
    direct = np.where(hits, direct, 0.0)
    veil = np.where(hits, veil, o.veiling + o.lamp_backscatter * cone)
    return direct.astype(np.float32), veil.astype(np.float32)


def blur_sigma(cam: Camera, o: Optics, r0: float) -> float:
    """The Gaussian blur [px] of a point at range r0: forward scatter growing with the optical
    length c r0, and half the defocus circle of a thin lens focused at focus_m."""
    fs = o.forward_scatter_px * o.water_c * r0
    defocus = 0.5 * cam.f * o.aperture_mm * 1e-3 * abs(1.0 / max(r0, 1e-3) - 1.0 / o.focus_m)
    return math.hypot(fs, defocus)


def image_velocity(cam: Camera, X: np.ndarray, v: np.ndarray, w: np.ndarray) -> np.ndarray:
    """d(u, v)/dt [px/s] of a world point at X (camera frame) for a camera moving at v
    (ground velocity) and turning at w (both in its frame): X' = -v - w x X."""
    Xd = -v - np.array(  # w x X, as np.cross forms it (a tenth of its time)
        [w[1] * X[2] - w[2] * X[1], w[2] * X[0] - w[0] * X[2], w[0] * X[1] - w[1] * X[0]]
    )
    Z = max(X[2], 1e-3)
    return cam.f * np.array([Xd[0] / Z - X[0] * Xd[2] / Z**2, Xd[1] / Z - X[1] * Xd[2] / Z**2])


def motion_kernel(blur: np.ndarray) -> np.ndarray | None:
    """A line kernel along the image displacement blur [px] over the exposure (None below a
    pixel)."""
    length = float(np.hypot(*blur))
    if length < 1.0:
        return None
    n = 2 * int(math.ceil(0.5 * length)) + 1
    k = np.zeros((n, n), np.float32)
    a, b = 0.5 * blur / length * (length - 1e-9)
    c = n // 2
    cv2.line(k, (int(round(c - a)), int(round(c - b))), (int(round(c + a)), int(round(c + b))), 1.0)
    return k / k.sum()


class Renderer:
    """A case's frames: its board (markers, with the patches that hide points for the whole
    case drawn on it), its camera and optics."""

    def __init__(
        self,
        cam: Camera,
        o: Optics,
        table: np.ndarray,
        family: str,
        hidden: np.ndarray | None = None,
    ) -> None:
        self.cam, self.o = cam, o
        self.side = board_side(table)
        tex = board_texture(table, family, o)
        if hidden is not None and len(hidden):
            silt(tex, self.side, hidden, 0.3 * float(np.min(table[:, 3])), o)
        self.levels = pyramid(tex)

    def frame(
        self, R: np.ndarray, d: np.ndarray, v: np.ndarray, w: np.ndarray, seed: int
    ) -> np.ndarray:
        """The 8-bit image (height, width) for rotation R, d = platform - camera (NED),
        ground velocity v and rate w (camera frame), the sensor noise drawn from seed."""
        cam, o = self.cam, self.o
        centre = R.T @ d  # the board's centre in the camera frame
        level = self._level(centre[2])
        tex = self.levels[level]
        H = board_to_image(cam, R, d, self.side, tex.shape[0])
        size = (cam.width, cam.height)
        rho = cv2.warpPerspective(tex, H, size, flags=cv2.INTER_LINEAR, borderValue=o.seabed)
        sigma = blur_sigma(cam, o, float(np.linalg.norm(centre)))
        if sigma > 0.3:
            rho = cv2.GaussianBlur(rho, (0, 0), sigma)
        kernel = motion_kernel(image_velocity(cam, centre, v, w) * o.exposure_s)
        if kernel is not None:
            rho = cv2.filter2D(rho, -1, kernel)
        direct, veil = illumination(cam, o, R, float(d[2]))
        return expose(o, rho, direct, veil, size, seed)

    def _level(self, Z: float) -> int:
        """The coarsest level whose resolution is at least the image's on the board."""
        image_ppm = self.cam.f / max(Z, 1e-3)
        ppm = self.levels[0].shape[0] / self.side
        level = 0
        while level + 1 < len(self.levels) and ppm / 2 >= image_ppm:
            ppm /= 2
            level += 1
        return level


def expose(o: Optics, rho, direct, veil, size: tuple[int, int], seed: int) -> np.ndarray:
    """S = rho A + B as electrons and 8-bit numbers. Auto-exposure brings the brightest white
    to target_level of the well: by a shorter exposure where the scene is bright, else by
    analogue gain (at most max_gain), which amplifies the shot and read noise with it."""
    g = o.target_level / max(float(np.max(o.white * direct + veil)), 1e-12)
    exposure, gain = min(g, 1.0), min(max(g, 1.0), o.max_gain)
    A = cv2.resize(direct, size, interpolation=cv2.INTER_LINEAR)
    B = cv2.resize(veil, size, interpolation=cv2.INTER_LINEAR)
    electrons = cv2.multiply(cv2.add(cv2.multiply(rho, A), B), o.full_well_e * exposure)
    spread = cv2.sqrt(cv2.add(electrons, o.read_noise_e**2))
    noise = unit_noise(seed, electrons.shape)
    dn = cv2.multiply(cv2.add(electrons, cv2.multiply(noise, spread)), 255.0 * gain / o.full_well_e)
    return cv2.convertScaleAbs(cv2.max(dn, 0.0))


@functools.cache
def _bank() -> np.ndarray:
    return np.random.default_rng(NOISE_BANK_SEED).standard_normal(NOISE_BANK, np.float32)


def unit_noise(seed: int, shape: tuple[int, int]) -> np.ndarray:
    """A frame's unit normal noise: a window of a bank drawn once a process, at an offset
    drawn from the frame's seed (a quarter of the time of drawing it anew, which was a
    fifth of a frame's; frames' windows overlap, pixels within one never repeat)."""
    n = shape[0] * shape[1]
    if n > NOISE_BANK // 2:
        return np.random.default_rng(seed).standard_normal(shape, np.float32)
    offset = int(np.random.default_rng(seed).integers(NOISE_BANK - n))
    return _bank()[offset : offset + n].reshape(shape)


def silt(tex: np.ndarray, side: float, points: np.ndarray, radius: float, o: Optics) -> None:
    """Grey patches (the seabed's reflectance) of radius [m] over the board's points (m, 2)
    [m] that the case hides: silt or growth that covers part of a marker."""
    n = tex.shape[0]
    ppm = n / side
    for x, y in points:
        centre = (int(round((x + 0.5 * side) * ppm)), int(round((y + 0.5 * side) * ppm)))
        cv2.circle(tex, centre, int(round(radius * ppm)), float(o.seabed), -1)
