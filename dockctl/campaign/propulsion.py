"""The `propulsion` section: ideal generalised forces, or thrusters with their layout,
limits, lag and deadband (model.md sec. 2.2)."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from dockctl.campaign.base import Floats
from dockctl.campaign.base import Section as _Model
from dockctl.limits import MAX_THRUSTERS


class Thruster(_Model):
    """One thruster: where it is and which way it pushes, in the body frame."""

    position_m: Floats(3) = Field(  # type: ignore[valid-type]
        (0.0, 0.0, 0.0), description="Position in the body frame (x fore, y starboard, z down) [m]."
    )
    direction: Floats(3) = Field(  # type: ignore[valid-type]
        (1.0, 0.0, 0.0), description="Direction of its forward thrust in the body frame (unit)."
    )
    max_forward_n: float = Field(30.0, gt=0, le=1e4, description="Forward thrust limit [N].")
    max_reverse_n: float | None = Field(
        None,
        gt=0,
        le=1e4,
        description="Reverse thrust limit (null: reverse_fraction of forward) [N].",
    )
    efficiency: float = Field(1.0, ge=0, le=1, description="Share of the thrust it delivers.")


class Propulsion(_Model):
    """How the commanded generalised force reaches the water (model.md sec. 2.2)."""

    model: Literal["ideal", "thrusters"] = Field(
        "ideal",
        description="ideal: the commanded force, clipped at the generalised bounds (the "
        "paper's); thrusters: allocated to the thrusters, each limited, lagged and deadbanded.",
    )
    thrusters: list[Thruster] | None = Field(
        None,
        min_length=1,
        max_length=MAX_THRUSTERS,
        description="The layout (null: the vehicle file's; HOME-I's is an assumption: two "
        "horizontal and two vertical thrusters 0.238 m either side of the centreline).",
    )
    reverse_fraction: float = Field(
        0.7, gt=0, le=1, description="Reverse limit as a share of forward, where not given."
    )
    time_constant_s: float = Field(
        0.0, ge=0, le=10, description="First-order time constant of every thruster (0: none) [s]."
    )
    supply_voltage_v: float | None = Field(
        None,
        gt=0,
        le=1000,
        description="The thrusters' supply voltage, where the vehicle file gives a thrust "
        "curve: the thrust delivered scales with its limits at this voltage, the allocation "
        "clipping at the rated voltage's; beyond the curve's table, its end values (null: "
        "the rated voltage) [V].",
    )
    deadband_fraction: float = Field(
        0.0,
        ge=0,
        lt=1,
        description="Commands below this share of the forward limit give no thrust.",
    )

    @model_validator(mode="after")
    def _a_layout_that_allocates(self) -> Propulsion:
        if self.thrusters is not None and (problem := layout_problem(self.thrusters)):
            raise ValueError(problem)
        return self


def layout_problem(thrusters: list[Thruster]) -> str | None:
    """Why a thruster layout cannot serve the laws (directions not unit vectors, or an axis
    of surge, heave, roll and yaw that no thrusts produce alone), or None."""
    for i, t in enumerate(thrusters):
        if abs(sum(d * d for d in t.direction) - 1.0) > 1e-6:
            return f"thrusters[{i}].direction: {list(t.direction)} is not a unit vector"
    B = actuated(thrusters)
    # below rank 4 some axis lies outside the thrusts' span (were every axis within it, the
    # span would be all four)
    missing = [name for name, e in zip(AXES, np.eye(4), strict=True) if not reaches(B, e)]
    return f"thrusters: the layout cannot produce {' or '.join(missing)}" if missing else None


AXES = ("surge", "heave", "roll", "yaw")  # the laws' axes, ACTUATED_ROWS of tau


def reaches(B: np.ndarray, e: np.ndarray) -> bool:
    """Whether some thrusts give the generalised force e (B f = e, to round-off)."""
    f = np.linalg.lstsq(B, e, rcond=None)[0]
    return bool(np.abs(B @ f - e).max() < 1e-9)


ACTUATED_ROWS = (0, 2, 3, 5)  # surge, heave, roll, yaw of the generalised force


def allocation_matrix(thrusters: list[Thruster]) -> np.ndarray:
    """B (6, n): thruster j's unit thrust gives the generalised force [d_j; r_j x d_j]."""
    B = np.zeros((6, len(thrusters)))
    for j, t in enumerate(thrusters):
        d, r = np.array(t.direction), np.array(t.position_m)
        B[:3, j], B[3:, j] = d, np.cross(r, d)
    return B


def actuated(thrusters: list[Thruster]) -> np.ndarray:
    """The rows of B the laws command (4, n)."""
    return allocation_matrix(thrusters)[list(ACTUATED_ROWS)]
