"""The `camera` section: the downward camera, the platform's pattern, and the frames that
fail (model.md sec. 6)."""

from __future__ import annotations

from pydantic import Field

from dockctl.campaign.base import Section as _Model
from dockctl.campaign.sensors import MAX_OUTAGES, Windows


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
