"""The `propulsion` section: ideal generalised forces, or thrusters with their layout,
limits, lag and deadband (model.md sec. 2.2)."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from dockctl.campaign.base import Floats
from dockctl.campaign.base import Section as _Model

# HOME-I's layout is not in the paper, which gives only the bounds of 60 N on tau_u and 10 N m
# on tau_r: two horizontal thrusters (surge, yaw by their difference) and two vertical ones
# (heave, roll by their difference), 30 N forward and 21 N reverse each, 0.238 m either side
# of the centreline, so that surge and heave alone reach 60 N and yaw and roll alone 10 N m
# (2 x 21 N x 0.238 m, the reverse thruster limiting). An assumption of dockctl's.
HOME_I_ARM = 10.0 / (2 * 21.0)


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


HOME_I_THRUSTERS = [
    Thruster(position_m=(0.0, -HOME_I_ARM, 0.0), direction=(1.0, 0.0, 0.0)),
    Thruster(position_m=(0.0, HOME_I_ARM, 0.0), direction=(1.0, 0.0, 0.0)),
    Thruster(position_m=(0.0, -HOME_I_ARM, 0.0), direction=(0.0, 0.0, 1.0)),
    Thruster(position_m=(0.0, HOME_I_ARM, 0.0), direction=(0.0, 0.0, 1.0)),
]
MAX_THRUSTERS = 8
# each thruster's name in the summaries (its saturation), in the order of the layout
THRUSTER_NAMES = tuple(f"thruster_{j + 1}" for j in range(MAX_THRUSTERS))


class Propulsion(_Model):
    """How the commanded generalised force reaches the water (model.md sec. 2.2)."""

    model: Literal["ideal", "thrusters"] = Field(
        "ideal",
        description="ideal: the commanded force, clipped at the generalised bounds (the "
        "paper's); thrusters: allocated to the thrusters, each limited, lagged and deadbanded.",
    )
    thrusters: list[Thruster] = Field(
        default_factory=lambda: list(HOME_I_THRUSTERS),
        min_length=1,
        max_length=MAX_THRUSTERS,
        description="The layout (default: HOME-I's, an assumption: two horizontal and two "
        "vertical thrusters 0.238 m either side of the centreline).",
    )
    reverse_fraction: float = Field(
        0.7, gt=0, le=1, description="Reverse limit as a share of forward, where not given."
    )
    time_constant_s: float = Field(
        0.0, ge=0, le=10, description="First-order time constant of every thruster (0: none) [s]."
    )
    deadband_fraction: float = Field(
        0.0,
        ge=0,
        lt=1,
        description="Commands below this share of the forward limit give no thrust.",
    )

    @model_validator(mode="after")
    def _directions_are_unit_vectors(self) -> Propulsion:
        for i, t in enumerate(self.thrusters):
            if abs(sum(d * d for d in t.direction) - 1.0) > 1e-6:
                raise ValueError(
                    f"thrusters[{i}].direction: {list(t.direction)} is not a unit vector"
                )
        if self.model == "thrusters" and np.linalg.matrix_rank(actuated(self)) < 4:
            raise ValueError(
                "thrusters: the layout cannot produce surge, heave, roll and yaw independently"
            )
        return self


ACTUATED_ROWS = (0, 2, 3, 5)  # surge, heave, roll, yaw of the generalised force


def allocation_matrix(p: Propulsion) -> np.ndarray:
    """B (6, n): thruster j's unit thrust gives the generalised force [d_j; r_j x d_j]."""
    B = np.zeros((6, len(p.thrusters)))
    for j, t in enumerate(p.thrusters):
        d, r = np.array(t.direction), np.array(t.position_m)
        B[:3, j], B[3:, j] = d, np.cross(r, d)
    return B


def actuated(p: Propulsion) -> np.ndarray:
    """The rows of B the laws command (4, n)."""
    return allocation_matrix(p)[list(ACTUATED_ROWS)]
