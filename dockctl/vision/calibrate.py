"""The point model calibrated against pixels (model.md sec. 6.4; `dockctl calibrate-camera`):
frames of a fiducial pattern rendered over a grid of height, lateral offset, tilt, water and
lamp, read by the detector, and the point model's per-marker detection and pixel noise
fitted to what it found.

What the pixels show is per marker: a marker is found whole or not at all, and whether
depends on its apparent size in pixels (a small marker far away is not read in clear water)
and on its contrast C = exp(-c r) (the water over the range r of its first corner), jointly
and not monotonically in C: the detector's adaptive threshold reads a board in a dark sea
worse than a veiled one. No two-factor law held to within 0.3 of the pixels' share in every
cell, so the calibration is the share found itself, in bins of apparent side and C, at the
campaign's lamp (`table`); then the pixel noise sigma_px that makes the point model's
(gain 1 / C) the detected corners' error about their projections (`pixel_noise`).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from scipy.special import ndtr

from dockctl.campaign.camera import Detection, Render
from dockctl.campaign.markers import MarkerLayout
from dockctl.sim.core.frames import rot_zyx
from dockctl.vision.detect import Detector
from dockctl.vision.render import Camera, Optics, Renderer

GRID = {
    "height_m": (0.3, 0.5, 0.8, 1.2, 1.8, 2.5, 3.0, 3.5),
    "offset_m": (0.0, 0.15, 0.3),
    "tilt_rad": (0.0, 0.1),
    "attenuation_per_m": (0.15, 0.4, 0.7, 1.0, 1.3),
    "lamp": (2.0, 4.0, 8.0),
}
HEADING = 0.3  # [rad]: the board turned in the image, as it is at a switch


@dataclass(frozen=True)
class Observations:
    """A marker in view a row: its grid cell, contrast C, apparent side [px], found; and the
    detected corners' squared errors [px^2] with their point-model gains."""

    cell: np.ndarray  # (n, 5): height, offset, tilt, attenuation, lamp
    C: np.ndarray
    side: np.ndarray
    found: np.ndarray
    err2: np.ndarray  # (m,) over the corners of the markers found
    gain: np.ndarray  # (m,)


def projections(
    cam: Camera, R: np.ndarray, d: np.ndarray, corners: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The corners' pixels (P, 2) in dockctl's image coordinates, their ranges (P,), and
    whether each is in view, for a camera R, d = platform centre - camera (NED)."""
    X = (R.T @ (np.c_[corners, np.zeros(len(corners))] + d).T).T
    Z = np.maximum(X[:, 2], 1e-6)
    uv = X[:, :2] * cam.f / Z[:, None] + [0.5 * cam.width, 0.5 * cam.height]
    inside = (X[:, 2] > 1e-6) & (uv[:, 0] >= 0) & (uv[:, 0] <= cam.width)
    inside &= (uv[:, 1] >= 0) & (uv[:, 1] <= cam.height)
    return uv, np.linalg.norm(X, axis=1), inside


def observe(pattern: MarkerLayout, render: Render, cam: Camera, frames: int) -> Observations:
    """Every grid cell's frames (each with its own noise), marker by marker."""
    table, corners = pattern.table(), pattern.corners()
    detector = Detector(pattern.family, table[:, 0])
    rows, C, side, found, err2, gain = [], [], [], [], [], []
    seed = 0
    for lamp, c in itertools.product(GRID["lamp"], GRID["attenuation_per_m"]):
        values = render.model_copy(update={"lamp": lamp}).optics(c, pattern)
        renderer = Renderer(cam, Optics(*values), table, pattern.family)
        poses = itertools.product(GRID["height_m"], GRID["offset_m"], GRID["tilt_rad"])
        for h, off, tilt in poses:
            R = np.empty((3, 3))
            rot_zyx(tilt, 0.5 * tilt, HEADING, R)
            d = np.array([-off, -0.5 * off, h])
            uv, r, inside = projections(cam, R, d, corners)
            seen = [(m, slice(4 * m, 4 * m + 4)) for m in range(len(table))]
            seen = [(m, k) for m, k in seen if inside[k].all()]
            for _ in range(frames):
                got, hit, _ = detector.points(renderer.frame(R, d, 0 * d, 0 * d, seed))
                seed += 1
                for m, k in seen:
                    quad = uv[k]
                    rows.append((h, off, tilt, c, lamp))
                    C.append(math.exp(-c * r[4 * m]))
                    side.append(np.mean(np.hypot(*(np.roll(quad, -1, 0) - quad).T)))
                    found.append(bool(hit[4 * m]))
                    if hit[4 * m]:
                        err2 += list(np.sum((got[k] - quad) ** 2, axis=1))
                        gain += [math.exp(c * rr) for rr in r[k]]
    return Observations(
        np.array(rows), np.array(C), np.array(side), np.array(found), np.array(err2), np.array(gain)
    )


SIDE_EDGES_PX = (0.0, 10.0, 14.0, 20.0, 28.0, 40.0, 56.0, 80.0, 1e4)
CONTRAST_EDGES = (0.0, 0.03, 0.07, 0.15, 0.25, 0.4, 0.6, 1.01)


def bins(obs: Observations) -> tuple[np.ndarray, np.ndarray]:
    """Each observed marker's side and contrast bins (the core's: the last bin holds what
    lies beyond the edges)."""
    i = np.clip(np.searchsorted(SIDE_EDGES_PX, obs.side, "right") - 1, 0, len(SIDE_EDGES_PX) - 2)
    j = np.clip(np.searchsorted(CONTRAST_EDGES, obs.C, "right") - 1, 0, len(CONTRAST_EDGES) - 2)
    return i, j


def table(obs: Observations, lamp: float) -> np.ndarray:
    """The share of markers found in each bin at that lamp, (k + 1/2) / (n + 1) of k found in
    n (Jeffreys' estimate); an empty bin takes the mean of its filled neighbours."""
    at = obs.cell[:, 4] == lamp
    i, j = bins(obs)
    shape = (len(SIDE_EDGES_PX) - 1, len(CONTRAST_EDGES) - 1)
    n, k = np.zeros(shape), np.zeros(shape)
    np.add.at(n, (i[at], j[at]), 1.0)
    np.add.at(k, (i[at], j[at]), obs.found[at].astype(float))
    p = np.where(n > 0, (k + 0.5) / (n + 1.0), np.nan)
    while np.isnan(p).any():
        padded = np.pad(p, 1, constant_values=np.nan)
        near = np.stack([padded[:-2, 1:-1], padded[2:, 1:-1], padded[1:-1, :-2], padded[1:-1, 2:]])
        known = ~np.isnan(near)
        total = np.where(known, near, 0.0).sum(axis=0)
        filled = np.where(known.any(axis=0), total / np.maximum(known.sum(axis=0), 1), np.nan)
        p = np.where(np.isnan(p), filled, p)
    return p


def pixel_noise(obs: Observations) -> float:
    """sigma_px [px a coordinate] of the detected corners about their projections, from their
    median (a corner refined off a dim edge by several pixels would swamp a mean; a circular
    normal's squared error has the median 2 ln 2 sigma^2). The pixels show no growth with the
    contrast model's gain 1 / C until it passes 10 (`noise_by_gain`), so the calibrated
    point model's noise is this, at any contrast."""
    return math.sqrt(float(np.median(obs.err2)) / (2.0 * math.log(2.0)))


def noise_by_gain(obs: Observations) -> dict[str, float]:
    """The detected corners' median error [px] by the contrast model's gain 1 / C."""
    out = {}
    for lo, hi in ((1, 1.5), (1.5, 3), (3, 10), (10, math.inf)):
        at = (obs.gain >= lo) & (obs.gain < hi)
        if at.any():
            out[f"{lo:g}-{hi:g}"] = round(math.sqrt(float(np.median(obs.err2[at]))), 3)
    return out


def uncalibrated(obs: Observations) -> np.ndarray:
    """A marker's chance in the contrast model of sec. 6.1 at camera.Detection's defaults."""
    d = Detection()
    return ndtr((d.contrast * obs.C - d.threshold) / d.contrast_noise)


def agreement(obs: Observations, found: np.ndarray, lamp: float) -> list[dict]:
    """By height and water, at that lamp: the markers in view, the share found in the
    pixels, and the share the point model expects, calibrated (found) and not."""
    i, j = bins(obs)
    calibrated, plain = found[i, j], uncalibrated(obs)
    out = []
    for h in GRID["height_m"]:
        for c in GRID["attenuation_per_m"]:
            at = (obs.cell[:, 0] == h) & (obs.cell[:, 3] == c) & (obs.cell[:, 4] == lamp)
            if at.any():
                row = {"height_m": h, "attenuation_per_m": c, "in_view": int(at.sum())}
                row["pixels"] = float(obs.found[at].mean())
                row["calibrated"] = float(calibrated[at].mean())
                row["uncalibrated"] = float(plain[at].mean())
                out.append(row)
    return out


def calibration(pattern: MarkerLayout, render: Render, cam: Camera, frames: int) -> dict:
    """The pattern's calibration (campaign.markers.Calibration) and its agreement table."""
    obs = observe(pattern, render, cam, frames)
    found = table(obs, render.lamp)
    axes = ", ".join(f"{k} {'/'.join(f'{v:g}' for v in vals)}" for k, vals in GRID.items())
    fitted = (
        f"dockctl calibrate-camera --frames {frames}: {axes}; fitted at lamp {render.lamp:g}; "
        f"{len(obs.found)} markers in view over the lamps, {int(obs.found.sum())} found"
    )
    cal = {
        "side_edges_px": list(SIDE_EDGES_PX),
        "contrast_edges": list(CONTRAST_EDGES),
        "found": np.round(found, 4).tolist(),
        "pixel_noise_px": round(pixel_noise(obs), 4),
        "fitted": fitted,
    }
    lamps = {float(lamp): float(obs.found[obs.cell[:, 4] == lamp].mean()) for lamp in GRID["lamp"]}
    return {
        "calibration": cal,
        "agreement": agreement(obs, found, render.lamp),
        "lamps": lamps,
        "noise_by_gain": noise_by_gain(obs),
    }
