"""The vehicle as a data file (model.md sec. 2): mass, inertia, added mass, damping, restoring
terms, generalised bounds and the thruster layout, in YAML, validated like a campaign.

A scenario names its vehicle by `vehicle.file`: a shipped name (`home_i`, the files of
dockctl/vehicles/) or a path, relative to the campaign file that names it. The campaign
loader resolves the path and validates the file (every problem located in it); the core
reads the numbers through `vehicle_model`, cached by path.
"""

from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    model_serializer,
    model_validator,
)

from dockctl.campaign import yamlsrc
from dockctl.campaign.base import Floats
from dockctl.campaign.located import validation_problems
from dockctl.campaign.propulsion import Thruster, allocation_matrix, layout_problem, reaches
from dockctl.errors import ScenarioError
from dockctl.limits import MAX_THRUSTERS, G

QUIET_WHEN_DEFAULT = ("z_b_m", "damping_quadratic", "thrust_curve")
SHIPPED = Path(__file__).resolve().parent.parent / "vehicles"
DEFAULT = "home_i"


class Bounds(BaseModel):
    """The generalised force's bounds, one axis at a time (the `ideal` propulsion's clip)."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    tau_u: float = Field(gt=0, le=1e5, description="Surge force [N].")
    tau_w: float = Field(gt=0, le=1e5, description="Heave force [N].")
    tau_p: float = Field(gt=0, le=1e5, description="Roll moment [N m].")
    tau_r: float = Field(gt=0, le=1e5, description="Yaw moment [N m].")
    tau_v: float | None = Field(
        None,
        gt=0,
        le=1e5,
        description="Sway force, for a vehicle whose thrusters can sway it (R17 steers it; "
        "null: they cannot, and sway is the water's to damp) [N].",
    )
    tau_q: float | None = Field(
        None,
        gt=0,
        le=1e5,
        description="Pitch moment, for a vehicle that can hold its pitch (R17; null: it cannot; "
        "its pitch is the restoring moment's) [N m].",
    )

    @model_serializer(mode="wrap")
    def _quiet_held(self, handler):
        """Bounds added since runs were first hashed: left out while null (runner.state)."""
        doc = handler(self)
        for name in HELD:
            if getattr(self, name) is None:
                doc.pop(name, None)
        return doc


HELD = {"tau_v": 1, "tau_q": 4}  # R17's axes, by their row of the generalised force


class ThrustCurve(BaseModel):
    """The thrusters' published limits against their supply voltage (model.md sec. 2.2): the
    most thrust forward and in reverse at each voltage of the table, linear between them. The
    allocation clips at the rated voltage's limits; the thrust delivered scales with the
    supply's, direction by direction."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    name: str = Field(min_length=1, max_length=100, description="The thruster's name.")
    source: str = Field(min_length=1, description="Where its curve comes from.")
    voltage_v: list[float] = Field(min_length=1, max_length=16, description="Voltages [V].")
    forward_n: list[float] = Field(min_length=1, max_length=16, description="Forward limit [N].")
    reverse_n: list[float] = Field(min_length=1, max_length=16, description="Reverse limit [N].")
    rated_voltage_v: float = Field(gt=0, le=1000, description="The allocation's voltage [V].")

    @model_validator(mode="after")
    def _a_table(self) -> ThrustCurve:
        n = len(self.voltage_v)
        for name in ("forward_n", "reverse_n"):
            if len(values := getattr(self, name)) != n:
                raise ValueError(f"{name}: {len(values)} values for {n} voltages")
            if min(values) <= 0:
                raise ValueError(f"{name}: every limit must be positive")
        if any(b <= a for a, b in zip(self.voltage_v, self.voltage_v[1:], strict=False)):
            raise ValueError("voltage_v: must increase")
        if not self.voltage_v[0] <= self.rated_voltage_v <= self.voltage_v[-1]:
            raise ValueError(f"rated_voltage_v: {self.rated_voltage_v:g} V is outside the table")
        return self

    def limits(self, volts):
        """The forward and reverse limits at a supply of volts, or at each case's (the table's
        end beyond it)."""
        v = self.voltage_v
        return np.interp(volts, v, self.forward_n), np.interp(volts, v, self.reverse_n)


class VehicleModel(BaseModel):
    """A vehicle of model.md sec. 2: M_RB from mass, z_g and the inertia's diagonal (the centre
    of gravity on the z axis, W = B), M_A, a linear and a quadratic damping, the centre of
    buoyancy on the z axis above the centre of gravity."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    name: str = Field(min_length=1, max_length=100, description="The vehicle's name.")
    source: str = Field(min_length=1, description="Where its numbers come from.")
    mass_kg: float = Field(gt=0, le=1e5, description="Mass m [kg].")
    z_g_m: float = Field(ge=0, le=10, description="Centre of gravity below the CO [m].")
    z_b_m: float = Field(
        0.0, ge=-10, le=10, description="Centre of buoyancy below the CO (negative: above) [m]."
    )
    inertia_kgm2: Floats(3) = Field(  # type: ignore[valid-type]
        description="I_x, I_y, I_z [kg m^2]."
    )
    added_mass: list[Floats(6)] = Field(  # type: ignore[valid-type]
        min_length=6, max_length=6, description="M_A (6 x 6, symmetric), row by row."
    )
    damping: Floats(6) = Field(  # type: ignore[valid-type]
        description="Diagonal of the linear damping D [N s/m, N m s/rad]."
    )
    damping_quadratic: Floats(6) = Field(  # type: ignore[valid-type]
        (0.0,) * 6,
        description="Diagonal of the quadratic damping D_q, D_q |nu| nu [N s^2/m^2, N m s^2].",
    )
    thrust_curve: ThrustCurve | None = Field(
        None,
        description="The thrusters' limits against voltage (null: each thruster's own limits).",
    )
    bounds: Bounds = Field(description="Generalised force bounds.")
    thrusters: list[Thruster] = Field(
        min_length=1, max_length=MAX_THRUSTERS, description="The thruster layout."
    )

    @model_serializer(mode="wrap")
    def _quiet_new_fields(self, handler):
        """The fields added since runs were first hashed (runner.state) are left out of a dump
        while at their defaults: HOME-I's file hashes as it did before them."""
        doc = handler(self)
        for name in QUIET_WHEN_DEFAULT:
            if getattr(self, name) == type(self).model_fields[name].default:
                doc.pop(name, None)
        return doc

    @model_validator(mode="after")
    def _physical(self) -> VehicleModel:
        M_A = np.array(self.added_mass)
        if not np.allclose(M_A, M_A.T, rtol=0, atol=1e-12):
            i, j = np.unravel_index(np.argmax(np.abs(M_A - M_A.T)), M_A.shape)
            raise ValueError(
                f"added_mass: not symmetric (row {i} column {j} {M_A[i, j]:g}, row {j} "
                f"column {i} {M_A[j, i]:g})"
            )
        if (least := min(self.inertia_kgm2)) <= 0:
            k = self.inertia_kgm2.index(least)
            raise ValueError(f"inertia_kgm2[{k}]: must be positive, not {least:g}")
        if problem := _dissipation_problem(self.damping, self.damping_quadratic):
            raise ValueError(problem)
        if self.z_g_m <= self.z_b_m:  # restoring (z_g - z_b) W: a top-heavy vehicle capsizes
            raise ValueError(
                f"z_g_m: the centre of gravity ({self.z_g_m:g} m) must lie below the centre of "
                f"buoyancy (z_b_m {self.z_b_m:g} m) for the restoring moment to right it"
            )
        # each part's kinetic energy is positive (so is then M_RB + M_A's): M_RB's needs each
        # inertia about the origin above m z_g^2 (the centre of gravity lies z_g below it)
        for field, name, M in (
            ("inertia_kgm2", "M_RB", rigid_body_mass(self)),
            ("added_mass", "M_A", M_A),
        ):
            if (least := np.linalg.eigvalsh(M).min()) <= 0:
                raise ValueError(
                    f"{field}: {name} is not positive definite (its least eigenvalue is "
                    f"{least:.4g})"
                )
        if problem := layout_problem(self.thrusters):
            raise ValueError(problem)
        for name, row in HELD.items():
            if getattr(self.bounds, name) is not None and not reaches(
                allocation_matrix(self.thrusters), np.eye(6)[row]
            ):
                raise ValueError(f"bounds: {name} is given but the thrusters cannot produce it")
        if self.thrust_curve is not None:
            for j, t in enumerate(self.thrusters):
                if t.model_fields_set & {"max_forward_n", "max_reverse_n"}:
                    raise ValueError(
                        f"thrusters[{j}]: its limits are the thrust_curve's; give them there"
                    )
        return self


def _dissipation_problem(linear, quadratic) -> str | None:
    """Why D nu + D_q |nu| nu does not take energy out on every axis, or None."""
    for name, values in (("damping", linear), ("damping_quadratic", quadratic)):
        if values[k := int(np.argmin(values))] < 0:  # negative damping would feed energy in
            return f"{name}[{k}]: must not be negative, not {values[k]:g}"
    for k, (d, dq) in enumerate(zip(linear, quadratic, strict=True)):
        if d == 0 and dq == 0:
            return f"damping[{k}]: axis {k} has neither linear nor quadratic damping"
    return None


def held_rows(v: VehicleModel) -> list[int]:
    """The rows of the generalised force R17 holds beside the laws' four (sway, pitch)."""
    return [row for name, row in HELD.items() if getattr(v.bounds, name) is not None]


def thruster_limits(v: VehicleModel) -> list[tuple[float, float | None]]:
    """Each thruster's forward and reverse limits [N] the allocation clips at: its own, or its
    thrust curve's at the rated voltage (a reverse limit not given: None, the propulsion
    section's share of forward)."""
    if v.thrust_curve is None:
        return [(t.max_forward_n, t.max_reverse_n) for t in v.thrusters]
    return [v.thrust_curve.limits(v.thrust_curve.rated_voltage_v)] * len(v.thrusters)


def supply_gains(v: VehicleModel, supply_v):
    """The thrust delivered at supply_v (a voltage, or each case's) over the allocation's,
    forward and in reverse (1 and 1 without a thrust curve or a supply voltage)."""
    c = v.thrust_curve
    if c is None or supply_v is None:
        return 1.0, 1.0
    (f0, r0), (f, r) = c.limits(c.rated_voltage_v), c.limits(supply_v)
    return f / f0, r / r0


def rigid_body_mass(v: VehicleModel, mass_error: float = 0.0) -> np.ndarray:
    """M_RB (6, 6) with r_g = (0, 0, z_g); a mass dispersion scales mass, inertia and m r_g."""
    m, mz = v.mass_kg, v.mass_kg * v.z_g_m
    M12 = np.array([[0.0, mz, 0.0], [-mz, 0.0, 0.0], [0.0, 0.0, 0.0]])  # -m S(r_g)
    M = np.block([[m * np.eye(3), M12], [M12.T, np.diag(v.inertia_kgm2)]])
    return (1.0 + mass_error) * M


def added_mass(v: VehicleModel, added_mass_error: float = 0.0) -> np.ndarray:
    """M_A (6, 6)."""
    return (1.0 + added_mass_error) * np.array(v.added_mass)


def mass_matrix(v: VehicleModel, mass_error: float = 0.0, added_mass_error: float = 0.0):
    """M = M_RB + M_A (6, 6) of a (possibly dispersed) vehicle."""
    return rigid_body_mass(v, mass_error) + added_mass(v, added_mass_error)


def damping(v: VehicleModel, damping_error: float = 0.0) -> np.ndarray:
    """Diagonal of the linear damping D (6,)."""
    return (1.0 + damping_error) * np.array(v.damping)


def quadratic_damping(v: VehicleModel, damping_error: float = 0.0) -> np.ndarray:
    """Diagonal of the quadratic damping D_q (6,), dispersed as D is."""
    return (1.0 + damping_error) * np.array(v.damping_quadratic)


def top_speed(tau: float, d: float, dq: float) -> float:
    """The speed u >= 0 at which d u + dq u^2 = tau."""
    return tau / d if dq == 0 else (math.sqrt(d * d + 4.0 * dq * tau) - d) / (2.0 * dq)


def restoring_scale(v: VehicleModel, mass_error: float = 0.0) -> float:
    """(z_g - z_b) W [N m], the scale of g(eta)'s moments (W = B = m g)."""
    return (v.z_g_m - v.z_b_m) * (1.0 + mass_error) * v.mass_kg * G


def campaign_vehicles(c) -> list[str]:
    """Every vehicle.file a campaign (campaign.models.Campaign) names: the base's, the sweep's
    values and a choice's, in that order, each once."""
    refs = [c.base.vehicle.file, *c.sweep.get("vehicle.file", [])]
    d = c.monte_carlo.params.get("vehicle.file") if c.monte_carlo else None
    refs += list(getattr(d, "values", None) or [])
    return list(dict.fromkeys(refs))


def resolve(ref: str, base_dir: Path | None) -> str:
    """A shipped name as it is; a path made absolute against base_dir (the campaign file's)."""
    if is_shipped(ref):
        return ref
    p = Path(ref).expanduser()
    return str(p if p.is_absolute() or base_dir is None else (base_dir / p).resolve())


def is_shipped(ref: str) -> bool:
    return "/" not in ref and "\\" not in ref and not ref.endswith((".yaml", ".yml"))


def shipped_names() -> list[str]:
    return sorted(p.stem for p in SHIPPED.glob("*.yaml"))


class NoVehicleError(ScenarioError):
    """A vehicle.file that names no file: its problem is the field's, not a file's."""

    def __init__(self, ref: str) -> None:
        self.reason = f"no such vehicle file (shipped: {', '.join(shipped_names())})"
        super().__init__([f"{ref}: {self.reason}"])


def vehicle_model(ref: str = DEFAULT) -> VehicleModel:
    """The vehicle a (resolved) vehicle.file names; NoVehicleError when there is no such file,
    ScenarioError, located in the file, when it is not a vehicle."""
    path = SHIPPED / f"{ref}.yaml" if is_shipped(ref) else Path(ref)
    try:
        stamp = path.stat().st_mtime_ns
    except OSError:
        raise NoVehicleError(ref) from None
    return _load(str(path), stamp)


@functools.lru_cache(maxsize=16)
def _load(path: str, stamp: int) -> VehicleModel:
    src = yamlsrc.load(path)
    if not isinstance(src.data, dict):
        raise ScenarioError([f"{path}:1:1: a vehicle file must be a mapping of keys"])
    try:
        return VehicleModel.model_validate(src.data)
    except ValidationError as exc:
        raise ScenarioError(validation_problems(exc, src, root=VehicleModel)) from None
