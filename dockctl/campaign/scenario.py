"""Scenario: every number of one simulated docking mission (model.md), validated by pydantic.

Defaults are the paper's values (model.md secs. 4, 5; the paper's secs. 4.1, 4.2). Angles a
user types are in degrees (`*_deg`); thresholds that model.md states in radians keep radians
(`*_rad`).
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field, create_model, model_serializer, model_validator

from dockctl.campaign.base import Floats
from dockctl.campaign.base import Section as _Model
from dockctl.campaign.camera import Camera, Water
from dockctl.campaign.control import Control
from dockctl.campaign.faults import Faults, fault_problem
from dockctl.campaign.propulsion import Propulsion
from dockctl.campaign.sensors import Navigation, Noise
from dockctl.campaign.waves import Site, Waves, platform_depth
from dockctl.limits import DOCKING_PARAMS, PREDOCK_PARAMS, USBL_MAX_DELAY_STEPS

# the fields added since campaigns were first hashed, which a dump leaves out at their defaults
QUIET_WHEN_DEFAULT = (
    *("waves", "site", "control.touchdown_gate", "control.weak_current_smoothing_s"),
    *("camera.model", "camera.render", "camera.pattern.markers", "camera.detection.calibration"),
    *("propulsion.supply_voltage_v", "control.gains", "control.k_pitch", "control.k_pitch_rate"),
    *("control.k_sway", "control.k_sway_offset"),
)
MAX_STEPS = 10**9  # control steps of one case at most: an hour at dt = 3.6 us, days of compute


class CurrentVariation(_Model):
    """A first-order Gauss-Markov (Ornstein-Uhlenbeck) process on the current's speed and
    direction about their mean (model.md sec. 2.1); sigma 0: constant."""

    tau_s: float = Field(30.0, gt=0, le=1e5, description="Correlation time tau [s].")
    sigma_mps: float = Field(
        0.0, ge=0, le=3.0, description="Stationary standard deviation of the speed [m/s]."
    )
    sigma_fraction: float = Field(
        0.0,
        ge=0,
        le=2.0,
        description="Added to sigma_mps as a fraction of the mean speed (0.3: 30% of it).",
    )
    sigma_direction_deg: float = Field(
        0.0, ge=0, le=180.0, description="Stationary standard deviation of the direction [deg]."
    )


class CurrentProfile(_Model):
    """How the speed varies with the height h above the seabed (model.md sec. 2.1)."""

    kind: Literal["uniform", "power_law"] = Field(
        "uniform", description="uniform: the same at every height; power_law: (h / h_ref)^exponent."
    )
    exponent: float = Field(
        1.0 / 7.0,
        gt=0,
        le=2,
        description="Power-law exponent (1/7: the bottom boundary layer of a tidal flow).",
    )
    reference_height_m: float = Field(
        3.0, gt=0, le=1000, description="Height above the seabed where the speed is the mean [m]."
    )
    platform_height_m: float = Field(
        0.5,
        ge=0,
        le=100,
        description="Height of the platform's surface above the seabed, and so of the vehicle's"
        " centre at touchdown [m]: the flow there is not the seabed's no-slip zero.",
    )


class CurrentStep(_Model):
    """A gust: the mean speed and direction change at a time (model.md sec. 2.1)."""

    time_s: float | None = Field(
        None, ge=0, le=36000, description="When the mean changes (null: never) [s]."
    )
    speed_change_mps: float = Field(0.0, ge=-3.0, le=3.0, description="Added to the speed [m/s].")
    direction_change_deg: float = Field(
        0.0, ge=-360.0, le=360.0, description="Added to the direction [deg]."
    )


class Current(_Model):
    """Ocean current, horizontal: constant in the world frame unless it varies in time
    (variation, step) or with the height above the seabed (profile)."""

    speed: float = Field(0.0, ge=0.0, le=3.0, description="Current speed V_w (mean) [m/s].")
    direction_deg: float = Field(
        0.0,
        ge=-360.0,
        le=360.0,
        description="Direction psi_w the water flows towards, clockwise from north (NED), "
        "mean [deg].",
    )
    variation: CurrentVariation = CurrentVariation()
    profile: CurrentProfile = CurrentProfile()
    step: CurrentStep = CurrentStep()


class Start(_Model):
    """Initial state, relative to the dynamic-positioning (DP) target above the platform."""

    x: float = Field(-10.0, ge=-1000, le=1000, description="North offset from the DP target [m].")
    y: float = Field(0.0, ge=-1000, le=1000, description="East offset from the DP target [m].")
    heading_deg: float = Field(
        math.degrees(0.2), ge=-360, le=360, description="Initial heading psi [deg]."
    )
    depth_offset: float = Field(
        0.0, ge=-2.0, le=2.0, description="Depth below the DP plane (positive down) [m]."
    )
    u: float = Field(0.0, ge=-3, le=3, description="Initial surge velocity u_r [m/s].")
    v: float = Field(0.0, ge=-3, le=3, description="Initial sway velocity v_r [m/s].")
    w: float = Field(0.0, ge=-3, le=3, description="Initial heave velocity w [m/s].")


class Vehicle(_Model):
    """The vehicle (its data file: model.md sec. 2) and the truth model's dispersion, relative
    changes of its matrices (0.1 = +10%)."""

    file: str = Field(
        "home_i",
        min_length=1,
        max_length=4096,
        description="A shipped vehicle (home_i: HOME-I, the paper's) or a vehicle file, its "
        "path relative to the campaign file.",
    )

    mass_error: float = Field(0.0, gt=-0.5, lt=1.0, description="Relative change of M_RB and W.")
    added_mass_error: float = Field(0.0, gt=-0.9, lt=2.0, description="Relative change of M_A.")
    damping_error: float = Field(0.0, gt=-0.9, lt=2.0, description="Relative change of D.")


class PredockEstimates(_Model):
    """Initial estimate theta^(0) of the step-1 reduced model (12) [kg, kg m^2, N s/m, N m s]."""

    m_u: float = Field(15.0, ge=-1e3, le=1e3, description="Surge mass m_u [kg].")
    m_v: float = Field(20.0, ge=-1e3, le=1e3, description="Sway mass m_v [kg].")
    d_u: float = Field(10.0, ge=-1e3, le=1e3, description="Surge damping d_u [N s/m].")
    m_r: float = Field(0.1, ge=-1e3, le=1e3, description="Yaw inertia m_r [kg m^2].")
    m_uv: float = Field(1.0, ge=-1e3, le=1e3, description="m_u - m_v [kg].")
    d_r: float = Field(1.0, ge=-1e3, le=1e3, description="Yaw damping d_r [N m s/rad].")


class DockingEstimates(_Model):
    """Initial estimate theta^_v(0) of the step-2 reduced model (13)."""

    m_u: float = Field(15.0, ge=-1e3, le=1e3, description="Surge mass m_u [kg].")
    d_u: float = Field(10.0, ge=-1e3, le=1e3, description="Surge damping d_u [N s/m].")
    m_p: float = Field(0.2, ge=-1e3, le=1e3, description="Roll inertia m_p [kg m^2].")
    m_vw: float = Field(0.0, ge=-1e3, le=1e3, description="m_v - m_w [kg].")
    d_p: float = Field(0.5, ge=-1e3, le=1e3, description="Roll damping d_p [N m s/rad].")
    m_w: float = Field(15.0, ge=-1e3, le=1e3, description="Heave mass m_w [kg].")
    m_v: float = Field(20.0, ge=-1e3, le=1e3, description="Sway mass m_v [kg].")
    d_w: float = Field(15.0, ge=-1e3, le=1e3, description="Heave damping d_w [N s/m].")


class _RelativeErrors(_Model):
    """Relative estimate errors: where set, the estimate is truth * (1 + error)."""


def _relative_errors(name: str, params: tuple[str, ...]) -> type[_Model]:
    fields = {
        p: (
            float | None,
            Field(None, ge=-10, le=10, description=f"Relative error of {p} (0.2 = +20%)."),
        )
        for p in params
    }
    return create_model(name, __base__=_RelativeErrors, **fields)


PredockErrors = _relative_errors("PredockErrors", PREDOCK_PARAMS)
DockingErrors = _relative_errors("DockingErrors", DOCKING_PARAMS)


class Estimates(_Model):
    """Initial parameter estimates of both adaptive laws: absolute values, or relative errors."""

    predock: PredockEstimates = PredockEstimates()
    docking: DockingEstimates = DockingEstimates()
    predock_error: PredockErrors = Field(  # type: ignore[valid-type]
        PredockErrors(), description="Step-1 estimates as relative errors of the truth."
    )
    docking_error: DockingErrors = Field(  # type: ignore[valid-type]
        DockingErrors(), description="Step-2 estimates as relative errors of the truth."
    )


class Observer(_Model):
    """Current observer (19) gains and initial current estimate."""

    k_ox1: float = Field(2.0, gt=0, le=1e3, description="Position gain, x [1/s].")
    k_oy1: float = Field(2.0, gt=0, le=1e3, description="Position gain, y [1/s].")
    k_ox2: float = Field(1.0, gt=0, le=1e3, description="Current gain, x [1/s^2].")
    k_oy2: float = Field(1.0, gt=0, le=1e3, description="Current gain, y [1/s^2].")
    initial_current: Floats(2) | None = Field(  # type: ignore[valid-type]
        None,
        description="Initial estimate (v^_wx, v^_wy), NED [m/s]. Default: the paper's (0.2, 0.2) "
        "when the mission starts in step 1; the true current for a step-2-only mission, which "
        "assumes step 1 has converged.",
    )


class PredockGains(_Model):
    """Step 1: kinematic law (20), adaptive dynamic law (25)/(28), auxiliary loops."""

    k_u: float = Field(0.1, gt=0, le=100, description="Distance gain k_u [1/s].")
    k_r: float = Field(1.0, gt=0, le=100, description="Bearing gain k_r [1/s].")
    k_tu: float = Field(50.0, gt=0, le=1e4, description="Surge tracking gain k_tu [N s/m].")
    k_tr: float = Field(20.0, gt=0, le=1e4, description="Yaw tracking gain k_tr [N m s].")
    adaptation: Floats(6) = Field(  # type: ignore[valid-type]
        (200.0, 500.0, 200.0, 100.0, 100.0, 100.0),
        description="Diagonal of Gamma for (m_u, m_v, d_u, m_r, m_uv, d_r).",
    )
    k_z: float = Field(40.0, ge=0, le=1e4, description="Depth-hold stiffness [N/m].")
    k_w: float = Field(20.0, ge=0, le=1e4, description="Depth-hold damping [N s/m].")
    k_phi: float = Field(2.0, ge=0, le=1e4, description="Roll-damping stiffness [N m/rad].")
    k_p: float = Field(1.0, ge=0, le=1e4, description="Roll-damping damping [N m s/rad].")


class DockingGains(_Model):
    """Step 2: visual-servo kinematic law (31), adaptive dynamic law (38)/(39), yaw hold."""

    k_eu: float = Field(0.7, gt=0, le=100, description="Visual error gain k_eu [1/s].")
    k_ev: float = Field(0.5, gt=0, le=100, description="Visual error gain k_ev [1/(m s)].")
    k_ew: float = Field(0.17, gt=0, le=100, description="Visual error gain k_ew [1/s].")
    k_tu2: float = Field(30.0, gt=0, le=1e4, description="Surge tracking gain k_tu2 [N s/m].")
    k_tw: float = Field(40.0, gt=0, le=1e4, description="Heave tracking gain k_tw [N s/m].")
    k_tp: float = Field(10.0, gt=0, le=1e4, description="Roll tracking gain k_tp [N m s].")
    w_0: float = Field(0.03, ge=0, le=1, description="Touchdown heave speed w_0 [m/s].")
    adaptation: Floats(8) = Field(  # type: ignore[valid-type]
        (100.0, 100.0, 10.0, 10.0, 10.0, 50.0, 100.0, 100.0),
        description="Diagonal of Gamma_v for (m_u, d_u, m_p, m_vw, d_p, m_w, m_v, d_w).",
    )
    k_psi: float = Field(5.0, ge=0, le=1e4, description="Yaw-hold stiffness [N m/rad].")
    k_rr: float = Field(2.0, ge=0, le=1e4, description="Yaw-hold damping [N m s/rad].")


class Platform(_Model):
    """Docking platform, centre in NED; the DP plane is z_r above its surface."""

    x: float = Field(0.0, ge=-1e4, le=1e4, description="Centre, north [m].")
    y: float = Field(0.0, ge=-1e4, le=1e4, description="Centre, east [m].")
    depth_m: float = Field(20.0, gt=0, le=1e4, description="Surface depth z (NED, down) [m].")
    z_r: float = Field(3.0, gt=0.2, le=50, description="DP-plane height Z_r above it [m].")


class Success(_Model):
    """Switching rule (model.md sec. 7) and touchdown success thresholds."""

    eps_switch_m: float = Field(0.3, gt=0, le=10, description="Switch when eps below [m].")
    heading_tolerance_rad: float = Field(
        0.15, gt=0, le=math.pi, description="Allowed |wrap(psi - psi^_w - pi)| at switch [rad]."
    )
    min_current_mps: float = Field(
        0.05, ge=0, le=3, description="Below this V^_w the heading test is skipped [m/s]."
    )
    settle_s: float = Field(3.0, ge=0, le=600, description="Switch condition held for [s].")
    landing_offset_m: float = Field(0.25, gt=0, le=10, description="Max horizontal offset [m].")
    touchdown_speed_mps: float = Field(
        0.25, gt=0, le=10, description="Max vertical speed at touchdown [m/s]."
    )
    tilt_rad: float = Field(0.35, gt=0, le=1.5, description="Max |phi|, |theta| at touchdown.")
    blind_height_m: float = Field(
        0.5, ge=0, le=50, description="Below this height losing the target is normal [m]."
    )
    lost_timeout_s: float = Field(
        2.0, ge=0, le=600, description="Target unseen this long above blind height: lost [s]."
    )
    max_horizontal_speed_mps: float | None = Field(
        None,
        gt=0,
        le=10,
        description="Max horizontal ground speed at touchdown, which a platform's guides can "
        "take (a landing that slides faster is a hard_landing); null for no limit [m/s].",
    )
    max_attitude_rad: float | None = Field(
        0.785,
        gt=0,
        le=math.pi,
        description="Safety envelope: the case ends `tumbled` once |phi| or |theta| exceeds it "
        "(default 45 deg, where no docking vehicle may go); null for none [rad].",
    )


class Scenario(_Model):
    """One docking mission. Every field defaults to the paper's value."""

    steps: Literal["both", "predock", "docking"] = Field(
        "both", description="Which steps run: the whole mission, step 1 only or step 2 only."
    )
    predock_hold: bool = Field(
        False,
        description="Step 1 only: keep positioning until the time limit instead of ending "
        "when the switch condition holds.",
    )
    current: Current = Current()
    start: Start = Start()
    vehicle: Vehicle = Vehicle()
    propulsion: Propulsion = Propulsion()
    estimates: Estimates = Estimates()
    observer: Observer = Observer()
    predock: PredockGains = PredockGains()
    docking: DockingGains = DockingGains()
    noise: Noise = Noise()
    navigation: Navigation = Navigation()
    control: Control = Control()
    camera: Camera = Camera()
    water: Water = Water()
    waves: Waves = Waves()
    site: Site = Site()
    platform: Platform = Platform()
    success: Success = Success()
    faults: Faults = Faults()
    dt: float = Field(0.01, gt=0, le=0.1, description="Control and integration step [s].")
    time_limit_s: float = Field(300.0, gt=0, le=36000, description="Mission time limit [s].")
    record_rate_hz: float = Field(50.0, gt=0, le=1000, description="Trajectory record rate.")

    @model_serializer(mode="wrap")
    def _quiet_new_sections(self, handler):
        """The sections added since campaigns were first hashed are left out of a dump
        while at their defaults: a campaign that uses none of them reads, hashes and logs
        as it did before them."""
        doc = handler(self)
        for path in QUIET_WHEN_DEFAULT:
            *sections, name = path.split(".")
            model, section = self, doc
            for key in sections:
                model, section = getattr(model, key), section[key]
            if getattr(model, name) == type(model).model_fields[name].default:
                section.pop(name, None)
        return doc

    @model_validator(mode="after")
    def _a_sane_step_count(self) -> Scenario:
        """At least one control step, and not so many that a case cannot end."""
        steps = self.time_limit_s / self.dt
        if steps < 1 - 1e-9:
            raise ValueError(
                f"time_limit_s: {self.time_limit_s:g} s is shorter than one step of dt = "
                f"{self.dt:g} s"
            )
        if steps > MAX_STEPS:
            raise ValueError(
                f"dt: {self.dt:g} s makes {steps:.3g} steps of time_limit_s = "
                f"{self.time_limit_s:g} s; at most {MAX_STEPS:.0e} (lengthen dt or shorten "
                "the mission)"
            )
        return self

    @model_validator(mode="after")
    def _latency_fits_the_filter(self) -> Scenario:
        steps = self.navigation.usbl.latency_s / self.dt
        if self.navigation.mode == "filtered" and steps >= USBL_MAX_DELAY_STEPS - 0.5:
            raise ValueError(
                f"navigation.usbl.latency_s: {self.navigation.usbl.latency_s:g} s is {steps:.0f} "
                f"steps of dt; the navigation filter keeps {USBL_MAX_DELAY_STEPS - 1} "
                "(shorten the latency or lengthen dt)"
            )
        return self

    @model_validator(mode="after")
    def _a_platform_under_water(self) -> Scenario:
        if self.site.depth_m is None:
            return self
        if (dp := platform_depth(self) - self.platform.z_r) < 1.0:
            raise ValueError(
                f"site.depth_m: {self.site.depth_m:g} m puts the DP plane {abs(dp):.2f} m "
                f"{'below' if dp >= 0 else 'above'} the surface; at least 1 m below (a deeper "
                "site or a lower platform.z_r)"
            )
        return self

    @model_validator(mode="after")
    def _faults_fit(self) -> Scenario:
        if problem := fault_problem(self.faults, self.propulsion):
            raise ValueError(problem)
        return self

    @model_validator(mode="after")
    def _a_filter_to_read_the_current_from(self) -> Scenario:
        if self.control.current_estimate == "filter" and self.navigation.mode != "filtered":
            raise ValueError(
                "control.current_estimate: filter reads the navigation filter's current, which "
                f"runs only with navigation.mode: filtered (not {self.navigation.mode})"
            )
        return self
