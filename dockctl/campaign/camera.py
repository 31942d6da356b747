"""The `camera` and `water` sections: the downward camera, the platform's pattern, the frames
that fail, and the water the camera looks through (model.md sec. 6)."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from dockctl.campaign.base import Section as _Model
from dockctl.campaign.sensors import Windows
from dockctl.limits import MAX_OUTAGES


class Pattern(_Model):
    """Feature points on the platform top: a square grid plus an optional nested square."""

    grid: int = Field(3, ge=2, le=6, description="Points per side of the outer grid.")
    span_m: float = Field(0.8, gt=0, le=10, description="Side of the outer grid [m].")
    nested_side_m: float = Field(
        0.12, ge=0, le=10, description="Side of the nested centre square; 0 for none [m]."
    )


class Occlusion(_Model):
    """Pattern points the camera cannot see: a fixed part of the pattern for the whole case
    (silt, marine growth; which points, drawn per case), and points hidden per frame."""

    fixed_fraction: float = Field(
        0.0, ge=0, lt=1, description="Share of the pattern hidden for the whole case."
    )
    per_frame: float = Field(
        0.0, ge=0, le=1, description="Chance that a point is hidden in a frame."
    )


class Detection(_Model):
    """When a pattern point is detected in attenuating water (model.md sec. 6.1): its contrast
    C = contrast exp(-c r) at range r, measured with Gaussian noise, must clear the threshold."""

    contrast: float = Field(
        1.0, gt=0, le=10, description="C_0, the pattern's inherent contrast (at range 0)."
    )
    threshold: float = Field(
        0.02, gt=0, le=10, description="C_t, the contrast a point's detection must clear."
    )
    contrast_noise: float = Field(
        0.005, gt=0, le=10, description="sigma_C, the noise of the measured contrast."
    )


class PointOutliers(_Model):
    """Detections displaced far from their point (a false match: growth, a reflection)."""

    probability: float = Field(0.0, ge=0, le=1, description="Chance a detected point is one.")
    magnitude_px: float = Field(
        40.0, ge=0, le=10000, description="Its displacement, in a random direction [px]."
    )


class Camera(_Model):
    """Downward pinhole camera at the vehicle's CO, axes = body axes (model.md sec. 6)."""

    enabled: bool = Field(
        True, description="Estimate e from pixels; false uses the geometric e of the true pose."
    )
    width_px: int = Field(640, ge=16, le=10000, description="Image width, along x_b [px].")
    height_px: int = Field(480, ge=16, le=10000, description="Image height, along y_b [px].")
    hfov_deg: float = Field(90.0, gt=1, lt=179, description="Horizontal field of view [deg].")
    frame_rate_hz: float | None = Field(
        None, gt=0, le=1000, description="Frames per second; null = every control step [Hz]."
    )
    pixel_noise_px: float = Field(0.0, ge=0, le=20, description="Pixel noise, std. dev. [px].")
    pattern: Pattern = Pattern()
    dead_reckoning: bool = Field(
        True, description="Propagate e by its kinematics while the target is not seen."
    )
    frame_loss: float = Field(
        0.0, ge=0, le=1, description="Chance that a frame is lost (no detection at all)."
    )
    occlusion: Occlusion = Occlusion()
    outages_s: Windows = Field(
        default_factory=list,
        max_length=MAX_OUTAGES,
        description="Camera blackouts [start, end] [s]: no frame sees the target in them.",
    )
    detection: Detection = Detection()
    outliers: PointOutliers = PointOutliers()
    fit: Literal["dlt", "ransac"] = Field(
        "dlt",
        description="dlt: the homography fitted to every detected point; ransac: to the "
        "largest set that one homography maps within inlier_px, the others rejected.",
    )
    inlier_px: float = Field(
        5.0, gt=0, le=1000, description="ransac: a point within this of the fit is an inlier [px]."
    )


# Beam attenuation coefficients c [1/m] that Petzold (1972, Scripps Visibility Laboratory
# report SIO 72-78) measured at 514 nm, as tabulated by Mobley's Ocean Optics Web Book
# ("Petzold's measurements"): the Tongue of the Ocean, Bahamas; the San Pedro Channel,
# California; San Diego Harbor.
WATER_PRESETS = {"clear_ocean": 0.1514, "coastal_ocean": 0.398, "turbid_harbor": 2.190}


class Water(_Model):
    """The water the camera looks through (model.md sec. 6.1): a pattern point's contrast
    falls as exp(-c r) with its range r (Duntley's law of contrast reduction)."""

    preset: Literal["none", "clear_ocean", "coastal_ocean", "turbid_harbor"] = Field(
        "none",
        description="none: no attenuation; otherwise c from Petzold's measurements "
        "(clear_ocean 0.151, coastal_ocean 0.398, turbid_harbor 2.19 /m).",
    )
    attenuation_per_m: float | None = Field(
        None, ge=0, le=20, description="c [1/m]; when given, it overrides the preset."
    )

    @property
    def c(self) -> float:
        """The beam attenuation coefficient in use [1/m]."""
        if self.attenuation_per_m is not None:
            return self.attenuation_per_m
        return WATER_PRESETS.get(self.preset, 0.0)


def focal_length(width: float, hfov_deg: float) -> float:
    """f [px] of a pinhole camera with horizontal field of view hfov_deg."""
    return 0.5 * width / np.tan(0.5 * np.radians(hfov_deg))


def pattern_points(grid: int, span: float, nested_side: float) -> np.ndarray:
    """Pattern in the platform plane, centred on the platform, (P, 2) [m]: grid + nested square."""
    g = np.linspace(-0.5 * span, 0.5 * span, grid)
    pts = [np.array([(a, b) for a in g for b in g])]
    if nested_side > 0:
        s = 0.5 * nested_side
        pts.append(np.array([(-s, -s), (-s, s), (s, -s), (s, s)]))
    return np.concatenate(pts)
