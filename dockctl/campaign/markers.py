"""A fiducial pattern as a data file (model.md sec. 6.3): the marker family a real detector
reads, each marker's id, centre and side on the platform top, and the board's reflectances.

`camera.pattern.markers` names one: a shipped name (the files of dockctl/patterns/). Its
markers' corners, in the order OpenCV's detector reports them, are the pattern's points for
both camera models: `points` projects them, `rendered` draws the markers and finds them.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from dockctl.campaign import yamlsrc
from dockctl.campaign.located import validation_problems
from dockctl.errors import ScenarioError
from dockctl.limits import CAL_CONTRASTS, CAL_SIDES, MAX_MARKERS

SHIPPED = Path(__file__).resolve().parent.parent / "patterns"
# OpenCV's predefined dictionaries a pattern may use, by their cv2.aruco names
FAMILIES = ("DICT_4X4_50", "DICT_5X5_100", "DICT_6X6_250", "DICT_APRILTAG_36h11")


class Marker(BaseModel):
    model_config = ConfigDict(extra="forbid")

    id: int = Field(ge=0, le=586, description="The marker's id in its family.")
    x: float = Field(ge=-5, le=5, description="Centre, north of the platform's centre [m].")
    y: float = Field(ge=-5, le=5, description="Centre, east of the platform's centre [m].")
    side: float = Field(gt=0.01, le=5, description="Side of its outer black border [m].")


class Calibration(BaseModel):
    """The point model fitted to what the detector finds in rendered frames (model.md sec.
    6.4, `dockctl calibrate-camera`): the share of markers found by apparent side [px] and
    contrast exp(-c r) bins, and the corners' pixel noise at contrast 1."""

    model_config = ConfigDict(extra="forbid")

    side_edges_px: list[float] = Field(min_length=CAL_SIDES + 1, max_length=CAL_SIDES + 1)
    contrast_edges: list[float] = Field(min_length=CAL_CONTRASTS + 1, max_length=CAL_CONTRASTS + 1)
    found: list[list[float]] = Field(min_length=CAL_SIDES, max_length=CAL_SIDES)
    pixel_noise_px: float = Field(ge=0, le=20)
    fitted: str = Field(description="How: the command, its grid and the frames it read.")

    @model_validator(mode="after")
    def _table(self) -> Calibration:
        for edges in (self.side_edges_px, self.contrast_edges):
            if any(b <= a for a, b in zip(edges, edges[1:], strict=False)):
                raise ValueError(f"bin edges must increase: {edges}")
        for row in self.found:
            if len(row) != CAL_CONTRASTS or not all(0 <= p <= 1 for p in row):
                raise ValueError(f"each row of found: {CAL_CONTRASTS} shares in [0, 1]")
        return self


class MarkerLayout(BaseModel):
    """Markers on a square white board centred on the platform, on the seabed."""

    model_config = ConfigDict(extra="forbid")

    family: Literal[FAMILIES] = Field(description="OpenCV's dictionary of the markers.")
    board_side_m: float = Field(gt=0.05, le=10, description="Side of the white board [m].")
    white: float = Field(0.85, gt=0, le=1, description="Reflectance of the board.")
    black: float = Field(0.05, ge=0, lt=1, description="Reflectance of the markers' black.")
    seabed: float = Field(0.25, ge=0, le=1, description="Reflectance of the seabed around.")
    markers: list[Marker] = Field(min_length=1, max_length=MAX_MARKERS)
    calibration: Calibration | None = None

    @model_validator(mode="after")
    def _fits(self) -> MarkerLayout:
        ids = [m.id for m in self.markers]
        if len(set(ids)) != len(ids):
            raise ValueError(f"marker ids repeat: {ids}")
        half = 0.5 * self.board_side_m
        for m in self.markers:
            if max(abs(m.x), abs(m.y)) + 0.5 * m.side > half:
                raise ValueError(f"marker {m.id} reaches past the board's edge ({half:g} m)")
        for i, a in enumerate(self.markers):
            for b in self.markers[i + 1 :]:
                gap = 0.5 * (a.side + b.side)
                if abs(a.x - b.x) < gap and abs(a.y - b.y) < gap:
                    raise ValueError(f"markers {a.id} and {b.id} overlap")
        if self.black >= self.white:
            raise ValueError("black must reflect less than white")
        return self

    def corners(self) -> np.ndarray:
        """(4 n, 2) [m]: each marker's corners as the detector orders them (its image's top
        left, top right, bottom right, bottom left; the image's columns run north)."""
        out = []
        for m in self.markers:
            h = 0.5 * m.side
            out += [(m.x - h, m.y - h), (m.x + h, m.y - h), (m.x + h, m.y + h), (m.x - h, m.y + h)]
        return np.array(out)

    def table(self) -> np.ndarray:
        """(n, 4): id, x, y, side a marker, as the core's constants carry them."""
        return np.array([(m.id, m.x, m.y, m.side) for m in self.markers], dtype=float)


def shipped_names() -> list[str]:
    return sorted(p.stem for p in SHIPPED.glob("*.yaml"))


@functools.cache
def layout(name: str) -> MarkerLayout:
    """The shipped pattern of that name; ScenarioError, located in its file, when it is not
    one (a name that is none is the campaign's problem: camera.Pattern checks it)."""
    path = SHIPPED / f"{name}.yaml"
    src = yamlsrc.load(str(path))
    try:
        return MarkerLayout.model_validate(src.data)
    except ValidationError as exc:
        raise ScenarioError(validation_problems(exc, src, root=MarkerLayout)) from None
