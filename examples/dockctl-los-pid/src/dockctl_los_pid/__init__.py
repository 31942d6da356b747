"""An example dockctl controller (docs/controllers.md): line-of-sight guidance with PID
loops to return and hold above the platform, and a simple visual servo to land.

Two controllers of the same laws: `los_pid`, compiled (numba cfuncs, dockctl_los_pid.laws),
and `los_pid_py`, the same functions run as plain Python (dockctl_los_pid.twin). This module
is what dockctl reads to validate a campaign: the declarations and the parameters' model.
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field

from dockctl.controller import Controller


class Params(BaseModel):
    """The controller's parameters, in the order its laws read them (laws.P_*)."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    u_max: float = Field(0.5, gt=0, le=2, description="Surge speed bound [m/s].")
    k_x: float = Field(0.25, gt=0, le=5, description="Ground speed per metre to go [1/s].")
    hold_radius_m: float = Field(
        1.5, gt=0, le=50, description="Within this the heading turns into the current [m]."
    )
    k_lat: float = Field(
        0.3, ge=0, le=5, description="Heading correction per metre of lateral error [rad/m]."
    )
    k_psi: float = Field(0.6, gt=0, le=10, description="Heading loop: yaw rate per rad [1/s].")
    r_max: float = Field(0.25, gt=0, le=2, description="Yaw rate demand bound [rad/s].")
    k_u: float = Field(1.0, gt=0, le=20, description="Surge speed loop, P [1/s].")
    k_iu: float = Field(0.1, ge=0, le=20, description="Surge speed loop, I [1/s^2].")
    k_r: float = Field(2.0, gt=0, le=20, description="Yaw rate loop, P [1/s].")
    k_z: float = Field(0.4, gt=0, le=10, description="Depth loop: heave speed per m [1/s].")
    k_w: float = Field(2.0, gt=0, le=20, description="Heave speed loop, P [1/s].")
    k_phi: float = Field(1.0, ge=0, le=20, description="Roll loop, P [1/s^2].")
    k_p: float = Field(2.0, ge=0, le=20, description="Roll rate loop, P [1/s].")
    k_eu: float = Field(0.3, gt=0, le=5, description="Servo: surge per m ahead [1/s].")
    k_ev: float = Field(0.2, ge=0, le=5, description="Servo: roll rate per m aside [1/(m s)].")
    k_ew: float = Field(0.2, gt=0, le=5, description="Servo: descent per m of height [1/s].")
    w_0: float = Field(0.05, ge=0, le=1, description="Servo: least descent speed [m/s].")
    switch_r_max: float = Field(
        0.05, gt=0, le=1, description="Switch to step 2 only below this yaw rate [rad/s]."
    )
    abort_offset_m: float = Field(
        0.0, ge=0, le=10, description="Abort a descent this far off the platform (0: never) [m]."
    )


COMPILED = Controller(
    "los_pid",
    hooks="dockctl_los_pid.laws:HOOKS",
    params=Params,
    state_size=2,
    description="line-of-sight guidance with PID loops and a simple visual servo (compiled)",
)
PYTHON = Controller(
    "los_pid_py",
    hooks="dockctl_los_pid.twin:LosPid",
    params=Params,
    state_size=2,
    description="the same laws as los_pid, run as plain Python",
)
