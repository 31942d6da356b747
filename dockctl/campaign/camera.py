"""The `camera` and `water` sections: the downward camera, the platform's pattern, the frames
that fail, and the water the camera looks through (model.md sec. 6)."""

from __future__ import annotations

import importlib.util
from typing import Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from dockctl.campaign import markers as _markers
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
    markers: str | None = Field(
        None,
        description="A shipped fiducial pattern (dockctl/patterns/, e.g. aruco_nested): its "
        "markers' corners are the points, in place of the grid (model.md sec. 6.3).",
    )

    @field_validator("markers")
    @classmethod
    def _shipped(cls, v: str | None) -> str | None:
        if v is not None and v not in _markers.shipped_names():
            names = ", ".join(_markers.shipped_names())
            raise ValueError(f"no such pattern {v!r} (shipped: {names})")
        return v

    def points(self) -> np.ndarray:
        """The pattern's points (P, 2) [m]: its markers' corners, or the grid's."""
        if self.markers is not None:
            return _markers.layout(self.markers).corners()
        return pattern_points(self.grid, self.span_m, self.nested_side_m)


class Render(_Model):
    """The rendered camera's optics and sensor (model.md sec. 6.4): what forms each frame
    of camera.model: rendered. Intensities are fractions of the sensor's well at its longest
    exposure; the water's attenuation is water.attenuation_per_m."""

    lamp: float = Field(
        4.0, ge=0, le=1e4, description="A white board 1 m ahead on the lamp's axis, in clear water."
    )
    lamp_beam_deg: float = Field(
        40.0, gt=1, lt=89, description="The lamp's half-power half-angle [deg]."
    )
    lamp_backscatter: float = Field(
        0.05, ge=0, le=10, description="The veil the lamp lights in deep water, on its axis."
    )
    ambient: float = Field(0.02, ge=0, le=100, description="Daylight at the board.")
    veiling: float = Field(0.02, ge=0, le=10, description="B_inf, the daylight's veiling light.")
    backscatter_ratio: float = Field(
        1.0, gt=0, le=10, description="beta_B / c, the backscatter's coefficient to the beam's."
    )
    forward_scatter_px: float = Field(
        0.5, ge=0, le=100, description="Forward-scatter blur per optical length c r [px]."
    )
    aperture_mm: float = Field(2.0, ge=0, le=100, description="Lens aperture diameter [mm].")
    focus_m: float = Field(2.0, gt=0.05, le=100, description="Focus distance [m].")
    exposure_s: float = Field(
        0.01, gt=0, le=1, description="The longest exposure: the motion blur's [s]."
    )
    full_well_e: float = Field(1e4, ge=100, le=1e7, description="Full-well capacity [e-].")
    read_noise_e: float = Field(5.0, ge=0, le=1000, description="Read noise [e-].")
    max_gain: float = Field(16.0, ge=1, le=1000, description="Auto-exposure's analogue gain limit.")
    target_level: float = Field(
        0.8, gt=0, le=1, description="Auto-exposure brings the brightest white to this level."
    )
    log_every: int = Field(
        1, ge=1, le=100000, description="A logged case keeps every this many frames' images."
    )

    def optics(self, water_c: float, pattern: _markers.MarkerLayout) -> list[float]:
        """The optical constants of a frame, as vision.render.OPTICS orders them."""
        own = [getattr(self, k) for k in type(self).model_fields if k != "log_every"]
        return [*own, water_c, pattern.white, pattern.black, pattern.seabed]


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
    calibration: Literal["pattern", "none"] = Field(
        "pattern",
        description="With a fiducial pattern (pattern.markers): pattern, a marker is found "
        "with the probability the pattern's calibration against pixels gives for its apparent "
        "side and contrast, and its corners have the calibration's noise in place of "
        "camera.pixel_noise_px (model.md sec. 6.4); none, the contrast model above.",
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
    pixel_noise_px: float = Field(
        0.0,
        ge=0,
        le=20,
        description="Pixel noise, std. dev. [px]; a calibrated fiducial pattern's and the "
        "rendered camera's are their own.",
    )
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
    model: Literal["points", "rendered"] = Field(
        "points",
        description="points: project the pattern, noise and detection drawn per point; "
        "rendered: draw each frame and find the markers with OpenCV (pattern.markers).",
    )
    render: Render = Render()

    @model_validator(mode="after")
    def _renderable(self) -> Camera:
        if self.model == "rendered" and self.pattern.markers is None:
            raise ValueError("camera.model: rendered draws markers: name camera.pattern.markers")
        if self.model == "rendered" and importlib.util.find_spec("cv2") is None:
            raise ValueError("camera.model: rendered needs OpenCV: pip install 'dockctl[vision]'")
        return self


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
