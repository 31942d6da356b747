"""The `control` section: which laws steer the vehicle, and the robust variant's parameters
(docs/robust.md)."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field, field_validator

from dockctl.campaign import controllers
from dockctl.campaign.base import Floats
from dockctl.campaign.base import Section as _Model


class TouchdownGate(_Model):
    """R15: step 2 stops its descent at height_m above the platform until the target is
    within offset_m and the vehicle's mean square speed over ground (over averaging_s) is
    below speed_mps squared, a lull of the waves; then it lands at descent_mps."""

    height_m: float | None = Field(
        None, gt=0, le=10, description="The gate's height (null: no gate; 0.15 in waves) [m]."
    )
    offset_m: float = Field(0.06, gt=0, le=1, description="The offset it waits for [m].")
    speed_mps: float = Field(
        0.06, gt=0, le=1, description="The RMS ground speed it waits for [m/s]."
    )
    averaging_s: float = Field(
        4.0, gt=0, le=60, description="The time over which that speed is averaged [s]."
    )
    descent_mps: float = Field(0.2, gt=0, le=1, description="The landing's heave speed [m/s].")
    pitch_rad: float = Field(
        0.08,
        gt=0,
        le=1.0,
        description="The landing is no faster than keeps the Munk moment within what the "
        "restoring moment holds at this pitch (R13's bound) [rad].",
    )


class Control(_Model):
    """Which laws steer the vehicle: the paper's (model.md secs. 4, 5), the robust variant
    (docs/robust.md), or an installed controller's (docs/controllers.md)."""

    variant: str = Field(
        "paper",
        description="paper: the paper's laws exactly; robust: docs/robust.md; or the name of "
        "an installed controller (dockctl controllers lists them).",
    )
    params: dict[str, Any] = Field(
        default_factory=dict,
        description="Installed controllers' parameters, by controller name (each validated "
        "by its own model; a controller not given here flies with its defaults).",
    )

    gains: Literal["explicit", "auto"] = Field(
        "explicit",
        description="explicit: every gain as given; auto: the gains given (HOME-I's tuned "
        "design, by default) scaled to the vehicle file's inertia, restoring moment and thrust "
        "envelope, loop by loop, and the initial estimates with them (docs/robust.md, 'Gains "
        "that follow the vehicle'; on HOME-I the identity).",
    )

    @field_validator("variant")
    @classmethod
    def _installed(cls, v: str) -> str:
        if problem := controllers.variant_problem(v):
            raise ValueError(problem)
        return v

    @field_validator("params")
    @classmethod
    def _own_models(cls, v: dict[str, Any]) -> dict[str, Any]:
        return controllers.validated_params(v)

    # the robust variant's own parameters (docs/robust.md, R1-R11); the paper's laws ignore them
    surge_limit_quiet: float | None = Field(
        None,
        gt=0,
        le=1.2,
        description="R1: the surge bound rises towards this multiple of U_crit while pitch "
        "and pitch rate are quiet, and falls back to surge_limit when they are not (null: a "
        "fixed surge_limit).",
    )
    surge_limit: float = Field(
        0.75, gt=0, le=1, description="R1: surge demand at most this share of the Munk speed."
    )
    command_filter_rad_s: float = Field(
        4.0, gt=0, le=100, description="R2: natural frequency of the command filters [rad/s]."
    )
    eps_floor_m: float = Field(0.5, gt=0, le=10, description="R3: 1/eps as 1/max(eps, this) [m].")
    max_yaw_rate_rad_s: float = Field(
        0.3, gt=0, le=5, description="R3: bound of the virtual yaw rate alpha_r [rad/s]."
    )
    near_distance_m: float = Field(
        1.5, gt=0, le=100, description="R3: within this the bearing feedback fades out [m]."
    )
    k_x: float = Field(
        0.1, gt=0, le=10, description="R3: surge gain on the along-heading error [1/s]."
    )
    k_i: float = Field(
        0.005, ge=0, le=10, description="R3: integral gain on the along-heading error [1/s^2]."
    )
    k_lat: float = Field(
        0.1, ge=0, le=10, description="R3: across-current correction near the target [1/s]."
    )
    k_hold: float = Field(
        0.3,
        gt=0,
        le=10,
        description="R3: yaw gain of the heading hold near the target (and R10's tracking) [1/s].",
    )
    hold_time_s: float = Field(
        2.0,
        gt=0,
        le=60,
        description="R3, R7: time constant of the low-pass on the hold's yaw rate demand and "
        "on step 2's heading offset [s].",
    )
    track_current: bool = Field(
        False,
        description="R10: step 2's heading follows the estimated current's direction as it "
        "moves (false: the heading into it at the switch).",
    )
    max_attempts: int = Field(
        1,
        ge=1,
        le=10,
        description="R11: descents a mission may start; a descent that is abandoned climbs back "
        "to the DP plane, holds and descends again (1: none abandoned).",
    )
    search_after_s: float | None = Field(
        None,
        gt=0,
        le=3600,
        description="Sec. 7's search descent: near the target without a sighting for this "
        "long, step 1 holds search_step_m lower, down to search_floor_m (null: never) [s].",
    )
    search_step_m: float = Field(0.5, gt=0, le=10, description="Its step down [m].")
    search_floor_m: float = Field(
        1.0, gt=0, le=100, description="Its lowest height above the platform [m]."
    )
    abort_height_m: float = Field(
        1.0, ge=0, le=50, description="R11: the offset and tilt rules hold below this [m]."
    )
    abort_offset_m: float | None = Field(
        None,
        gt=0,
        le=10,
        description="R11: abandon a descent whose estimated horizontal offset passes this "
        "below abort_height (null: never) [m].",
    )
    abort_tilt_rad: float | None = Field(
        None,
        gt=0,
        le=1.5,
        description="R11: abandon a descent whose estimated roll or pitch passes this below "
        "abort_height (null: never) [rad].",
    )
    estimate_bounds: Floats(2) = Field(  # type: ignore[valid-type]
        (0.25, 4.0), description="R4: estimates projected onto these multiples of the nominal."
    )
    h_floor_m: float = Field(0.4, gt=0, le=10, description="R5: 1/h as 1/max(h, this) [m].")
    level_height_m: float = Field(
        0.0, ge=0, le=10, description="R5: below this height the roll law levels the vehicle [m]."
    )
    max_roll_rad: float = Field(
        0.25, gt=0, le=1.5, description="R5: roll beyond this is pushed back [rad]."
    )
    k_roll: float = Field(2.0, gt=0, le=100, description="R5: roll-angle feedback gain [1/s].")
    switch_max_yaw_rate_rad_s: float = Field(
        0.03, gt=0, le=5, description="R6: switch only below this yaw rate [rad/s]."
    )
    switch_max_eps_m: float = Field(
        0.1, gt=0, le=10, description="R6: and closer than this to the DP target [m]."
    )
    switch_max_lateral_speed_mps: float = Field(
        0.03, gt=0, le=5, description="R6: and below this lateral ground speed [m/s]."
    )
    switch_wait_s: float | None = Field(
        None,
        ge=0,
        le=3600,
        description="R6: once sec. 7's switch condition has held this long in all, the "
        "still-vehicle thresholds are doubled (null: never) [s].",
    )
    k_lat_docking: float = Field(
        0.0,
        ge=0,
        le=10,
        description="R7: step 2 turns its heading off the current's by k e_y / max(V^_w, 0.2) "
        "to move across it onto the target (0: none) [1/s].",
    )
    crab_lead_s: float = Field(
        0.0,
        ge=0,
        le=10,
        description="R12: the crab steers the offset its lateral ground speed carries it to in "
        "this time, e_y - T v_s, not e_y (0: the offset alone) [s].",
    )
    descent_pitch_rad: float | None = Field(
        None,
        gt=0,
        le=1.0,
        description="R13: step 2 descends no faster than keeps the Munk moment (m_w - m_u) u w "
        "within what the restoring moment holds at this pitch, w <= U_crit^2 sin(pitch) / |u| "
        "(null: no bound) [rad].",
    )
    k_roll_lateral: float = Field(
        0.0,
        ge=0,
        le=100,
        description="R8: step 2 steers its lateral offset e_y by the roll angle, "
        "phi_d = -sat(k (e_y - 2 s v_s), max_roll), tilting the heave thrust towards the target "
        "(0: law (31)'s line-of-sight roll) [rad/m].",
    )
    touchdown_speed_mps: float | None = Field(
        None,
        gt=0,
        le=1,
        description="R8: the robust variant's w_0, the heave speed of the last, blind part of "
        "the descent (null: docking.w_0) [m/s].",
    )
    touchdown_gate: TouchdownGate = TouchdownGate()
    weak_current_smoothing_s: float = Field(
        0.0,
        ge=0,
        le=600,
        description="R16: where the current estimate low-passed over this time constant is "
        "weak (below twice success.min_current_mps), its speed and direction are the laws' "
        "and the switch's, so that the waves' orbital flow does not spin the heading round "
        "(0: the estimate itself) [s].",
    )
    k_pitch: float = Field(
        0.0,
        ge=0,
        le=1e6,
        description="R17: pitch hold stiffness, tau_q = -k theta - k_pitch_rate q, for a vehicle "
        "file with a pitch bound (bounds.tau_q), in either variant (0: none; with gains: auto, "
        "derived from the vehicle) [N m/rad].",
    )
    k_pitch_rate: float = Field(
        0.0, ge=0, le=1e6, description="R17: pitch hold damping [N m s/rad]."
    )
    k_sway: float = Field(
        0.0,
        ge=0,
        le=1e6,
        description="R17: sway by the thrusters, tau_v = -k (v_s - v_d) onto the target "
        "(k_sway_offset), for a vehicle file with a sway bound (bounds.tau_v; 0: none; auto: "
        "from the vehicle) [N s/m].",
    )
    k_sway_offset: float = Field(
        0.0,
        ge=0,
        le=10,
        description="R17: the sway damping tracks a lateral speed over ground k e_y, at most "
        "0.1 m/s, onto the target across the heading (0: sway damped against the water) [1/s].",
    )
    current_estimate: Literal["observer", "filter"] = Field(
        "observer",
        description="R9: where the laws read the current from: observer (19), or the "
        "navigation filter, whose estimate the DVL's ground velocity anchors "
        "(navigation.mode: filtered).",
    )
