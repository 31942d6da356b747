"""The `waves` and `site` sections: a directional sea over water of a known depth (model.md
sec. 2.3), the seabed the platform stands on."""

from __future__ import annotations

from typing import Any

from pydantic import Field, model_validator

from dockctl.campaign.base import Section as _Model
from dockctl.limits import MAX_WAVES

# Sea-state presets: the significant height H_s [m] is the middle of the WMO sea-state
# code's range (WMO code table 3700: 0 calm, 1 0-0.1 m, 2 0.1-0.5, 3 0.5-1.25, 4 1.25-2.5,
# 5 2.5-4, 6 4-6 m), and the peak period T_p [s] the most probable modal period of that sea
# state in the open North Atlantic (Lee and Bales 1984, as tabulated in NATO STANAG 4194);
# sea state 1's, which that table leaves out, is dockctl's: a ripple's.
SEA_STATES = {
    0: (0.0, 7.5),
    1: (0.05, 2.0),
    2: (0.3, 7.5),
    3: (0.875, 7.5),
    4: (1.875, 8.8),
    5: (3.25, 9.7),
    6: (5.0, 12.4),
}


class Waves(_Model):
    """A directional sea (model.md sec. 2.3): a JONSWAP spectrum of significant height H_s
    and peak period T_p spread about a mean direction by cos-2s, as a sum of components
    drawn per case from its seed. No waves unless a sea state or a height is given."""

    sea_state: int | None = Field(
        None,
        ge=0,
        le=6,
        description="WMO sea-state code 0-6: H_s and T_p of its preset (significant_height_m "
        "and peak_period_s override them).",
    )
    significant_height_m: float | None = Field(
        None, ge=0, le=20, description="Significant wave height H_s = 4 sqrt(m0) [m]."
    )
    peak_period_s: float | None = Field(
        None, ge=1, le=30, description="Peak period T_p = 2 pi / omega_p [s]."
    )
    peak_enhancement: float = Field(
        3.3, ge=1, le=10, description="JONSWAP's gamma (3.3: a growing sea; 1: Pierson-Moskowitz)."
    )
    direction_deg: float = Field(
        0.0,
        ge=-360,
        le=360,
        description="Mean direction the waves travel towards, clockwise from north (as the "
        "current's) [deg].",
    )
    spreading_s: float = Field(
        10.0, ge=1, le=1000, description="s of the cos-2s spreading (large: long-crested)."
    )
    components: int = Field(
        128, ge=1, le=MAX_WAVES, description="Components of the sum, drawn per case."
    )
    update_hz: float = Field(
        10.0,
        gt=0,
        le=1000,
        description="Rate of the kinematics' exact evaluation, carried between by their "
        "rates [Hz] (at most the control rate).",
    )

    @property
    def height_period(self) -> tuple[float, float]:
        """(H_s, T_p) in use: the given ones, else the sea state's; H_s 0 for no waves."""
        hs, tp = SEA_STATES.get(self.sea_state, (0.0, 8.0))
        if self.significant_height_m is not None:
            hs = self.significant_height_m
        return hs, self.peak_period_s if self.peak_period_s is not None else tp

    @model_validator(mode="after")
    def _a_period_for_a_height(self) -> Waves:
        if self.significant_height_m and self.sea_state is None and self.peak_period_s is None:
            raise ValueError(
                "significant_height_m: a height needs peak_period_s (or a sea_state to take "
                "it from)"
            )
        return self


class Site(_Model):
    """Where the platform stands: the water's depth, the seabed's."""

    depth_m: float | None = Field(
        None,
        gt=0,
        le=1e4,
        description="Water depth h at the platform [m]; the platform stands on the seabed, "
        "its surface current.profile.platform_height_m above it (platform.depth_m is then not "
        "read); null: the seabed lies that height below platform.depth_m.",
    )


def platform_depth(s: Any) -> float:
    """The depth of the platform's surface [m]: on the seabed of site.depth_m, else
    platform.depth_m."""
    if s.site.depth_m is not None:
        return s.site.depth_m - s.current.profile.platform_height_m
    return s.platform.depth_m


def water_depth(s: Any) -> float:
    """The water depth h at the platform [m] (the seabed's)."""
    if s.site.depth_m is not None:
        return s.site.depth_m
    return s.platform.depth_m + s.current.profile.platform_height_m
