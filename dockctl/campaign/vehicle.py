"""The vehicle as a data file (model.md sec. 2): mass, inertia, added mass, damping, restoring
terms, generalised bounds and the thruster layout, in YAML, validated like a campaign.

A scenario names its vehicle by `vehicle.file`: a shipped name (`home_i`, the files of
dockctl/vehicles/) or a path, relative to the campaign file that names it. The campaign
loader resolves the path and validates the file (every problem located in it); the core
reads the numbers through `vehicle_model`, cached by path.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from dockctl.campaign import yamlsrc
from dockctl.campaign.base import Floats
from dockctl.campaign.located import validation_problems
from dockctl.campaign.propulsion import Thruster, layout_problem
from dockctl.errors import ScenarioError
from dockctl.limits import MAX_THRUSTERS, G

SHIPPED = Path(__file__).resolve().parent.parent / "vehicles"
DEFAULT = "home_i"


class Bounds(BaseModel):
    """The generalised force's bounds, one axis at a time (the `ideal` propulsion's clip)."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    tau_u: float = Field(gt=0, le=1e5, description="Surge force [N].")
    tau_w: float = Field(gt=0, le=1e5, description="Heave force [N].")
    tau_p: float = Field(gt=0, le=1e5, description="Roll moment [N m].")
    tau_r: float = Field(gt=0, le=1e5, description="Yaw moment [N m].")


class VehicleModel(BaseModel):
    """A vehicle of model.md sec. 2: M_RB from mass, z_g and the inertia's diagonal (the centre
    of gravity on the z axis below the centre of buoyancy, W = B), M_A, a linear damping."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    name: str = Field(min_length=1, max_length=100, description="The vehicle's name.")
    source: str = Field(min_length=1, description="Where its numbers come from.")
    mass_kg: float = Field(gt=0, le=1e5, description="Mass m [kg].")
    z_g_m: float = Field(gt=0, le=10, description="Centre of gravity below the CO [m].")
    inertia_kgm2: Floats(3) = Field(  # type: ignore[valid-type]
        description="I_x, I_y, I_z [kg m^2]."
    )
    added_mass: list[Floats(6)] = Field(  # type: ignore[valid-type]
        min_length=6, max_length=6, description="M_A (6 x 6, symmetric), row by row."
    )
    damping: Floats(6) = Field(  # type: ignore[valid-type]
        description="Diagonal of the linear damping D [N s/m, N m s/rad]."
    )
    bounds: Bounds = Field(description="Generalised force bounds.")
    thrusters: list[Thruster] = Field(
        min_length=1, max_length=MAX_THRUSTERS, description="The thruster layout."
    )

    @model_validator(mode="after")
    def _physical(self) -> VehicleModel:
        M_A = np.array(self.added_mass)
        if not np.allclose(M_A, M_A.T, rtol=0, atol=1e-12):
            i, j = np.unravel_index(np.argmax(np.abs(M_A - M_A.T)), M_A.shape)
            raise ValueError(
                f"added_mass: not symmetric (row {i} column {j} {M_A[i, j]:g}, row {j} "
                f"column {i} {M_A[j, i]:g})"
            )
        for name in ("inertia_kgm2", "damping"):  # damping at or below 0 would feed energy in
            values = getattr(self, name)
            if values[k := int(np.argmin(values))] <= 0:
                raise ValueError(f"{name}[{k}]: must be positive, not {values[k]:g}")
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
        return self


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


def restoring_scale(v: VehicleModel, mass_error: float = 0.0) -> float:
    """z_g W [N m], the scale of g(eta)'s moments (W = B = m g)."""
    return v.z_g_m * (1.0 + mass_error) * v.mass_kg * G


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
