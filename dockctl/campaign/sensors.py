"""The navigation sections of a scenario: white noise, and the sensors of the filtered mode
(model.md sec. 3; the filter is sim/core/navfilter.py)."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import AfterValidator, Field

from dockctl.campaign.base import Floats
from dockctl.campaign.base import Section as _Model
from dockctl.limits import MAX_OUTAGES


class Noise(_Model):
    """Gaussian navigation noise, standard deviation per channel (0 = exact)."""

    position_m: float = Field(0.0, ge=0, le=10, description="x, y, z [m].")
    attitude_rad: float = Field(0.0, ge=0, le=1, description="phi, theta, psi [rad].")
    velocity_mps: float = Field(0.0, ge=0, le=1, description="u_r, v_r, w [m/s].")
    rate_radps: float = Field(0.0, ge=0, le=1, description="p, q, r [rad/s].")


def _ordered(windows: list[tuple[float, float]]) -> list[tuple[float, float]]:
    for i, (a, b) in enumerate(windows):
        if not 0 <= a < b:
            raise ValueError(f"window {i}: [{a}, {b}] is not 0 <= start < end")
    return windows


# time windows [start, end] [s], each 0 <= start < end (outages of a sensor or the camera)
Windows = Annotated[list[Floats(2)], AfterValidator(_ordered)]  # type: ignore[valid-type]


class Dropout(_Model):
    """Samples that never arrive: each with a probability, and all of them in outage windows."""

    probability: float = Field(0.0, ge=0, le=1, description="Chance that a sample is lost.")
    windows_s: Windows = Field(
        default_factory=list,
        max_length=MAX_OUTAGES,
        description="Outages [start, end] [s]: every sample in them is lost.",
    )


class Outliers(_Model):
    """Samples off by a gross error (multipath, a bad bottom lock): with a probability, of a
    magnitude in a random direction."""

    probability: float = Field(0.0, ge=0, le=1, description="Chance that a sample is one.")
    magnitude: float = Field(
        1.0, ge=0, le=1000, description="Its size, in the sensor's unit [m or m/s]."
    )


class Usbl(_Model):
    """Acoustic position fix relative to the platform (USBL), horizontal."""

    rate_hz: float = Field(1.0, gt=0, le=100, description="Fixes per second [Hz].")
    sigma_m: float = Field(0.05, ge=0, le=10, description="Noise per horizontal axis [m].")
    latency_s: float = Field(0.2, ge=0, le=0.5, description="Age of a fix when it arrives [s].")
    dropout: Dropout = Dropout()
    outliers: Outliers = Outliers()


class Dvl(_Model):
    """Doppler velocity log: velocity over ground in the body frame."""

    rate_hz: float = Field(5.0, gt=0, le=100, description="Samples per second [Hz].")
    sigma_mps: float = Field(0.01, ge=0, le=1, description="Noise per axis [m/s].")
    dropout: Dropout = Dropout()
    outliers: Outliers = Outliers()


class DepthSensor(_Model):
    """Pressure depth sensor."""

    rate_hz: float = Field(10.0, gt=0, le=100, description="Samples per second [Hz].")
    sigma_m: float = Field(0.01, ge=0, le=1, description="Noise [m].")
    dropout: Dropout = Dropout()
    outliers: Outliers = Outliers()


class Ahrs(_Model):
    """Attitude and heading reference system."""

    rate_hz: float = Field(50.0, gt=0, le=1000, description="Samples per second [Hz].")
    sigma_roll_pitch_rad: float = Field(0.003, ge=0, le=0.5, description="Roll, pitch [rad].")
    sigma_heading_rad: float = Field(0.01, ge=0, le=0.5, description="Heading noise [rad].")
    heading_bias_rad: float = Field(
        0.02, ge=0, le=0.5, description="Std. dev. of a heading bias drawn once per case [rad]."
    )


class Gyro(_Model):
    """Rate gyros."""

    rate_hz: float = Field(100.0, gt=0, le=1000, description="Samples per second [Hz].")
    sigma_radps: float = Field(0.002, ge=0, le=0.5, description="Noise per axis [rad/s].")


class FilterTuning(_Model):
    """The navigation filter's own figures of its sensors' noise (model.md sec. 3.1): its
    initial covariance, measurement covariances and innovation gate take these, never the
    sensors' true noise above (which a campaign may draw). The defaults are the sensors'
    nominal figures."""

    usbl_sigma_m: float = Field(0.05, gt=0, le=10, description="USBL fix, per axis [m].")
    dvl_sigma_mps: float = Field(0.01, gt=0, le=1, description="DVL, per axis [m/s].")
    depth_sigma_m: float = Field(0.01, gt=0, le=1, description="Depth sensor [m].")


class Navigation(_Model):
    """What the controllers are told of the state (model.md sec. 3).

    white: the truth plus the `noise` section's white noise on every channel at every step
    (no noise by default: the truth); ideal: the truth; filtered: the sensors below at their
    own rates, fused by the navigation filter (sim/core/navfilter.py) into the state estimate.
    """

    mode: Literal["white", "ideal", "filtered"] = Field(
        "white", description="white | ideal | filtered (see the section's description)."
    )
    usbl: Usbl = Usbl()
    dvl: Dvl = Dvl()
    depth: DepthSensor = DepthSensor()
    ahrs: Ahrs = Ahrs()
    gyro: Gyro = Gyro()
    filter: FilterTuning = FilterTuning()
    gate_probability: float | None = Field(
        None,
        gt=0,
        lt=1,
        description="The filter rejects a USBL, DVL or depth sample whose innovation a "
        "chi-square test on its covariance puts beyond this quantile (0.999: one good sample "
        "in a thousand; null: every sample is used).",
    )
    current_walk: float = Field(
        1e-5,
        ge=0,
        le=1.0,
        description="How fast the filter lets its current estimate move: the variance rate of "
        "its random walk [(m/s)^2/s] (1e-5: nearly constant; a moving sea wants 1e-4 to 1e-3).",
    )
