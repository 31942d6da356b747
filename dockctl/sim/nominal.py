"""What packing (sim.pack) needs of a vehicle file, computed once a file: the truth's
undispersed matrices, and the nominal model, which is all that a controller or the
navigation filter may know of the vehicle (model.md sec. 2); and a plugin controller's
constants (sim.core.hooks): its parameters and that nominal model."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dockctl.campaign import controllers
from dockctl.campaign.propulsion import ACTUATED_ROWS, actuated, allocation_matrix
from dockctl.campaign.scenario import Scenario
from dockctl.campaign.vehicle import (
    HELD,
    VehicleModel,
    added_mass,
    damping,
    held_rows,
    restoring_scale,
    rigid_body_mass,
    vehicle_model,
)
from dockctl.sim.core.layout import CHANNELS_KEPT
from dockctl.sim.core.vehicle import ACTUATORS, true_docking_theta, true_predock_theta


@dataclass(frozen=True)
class Known:
    """What packing needs of a vehicle file, computed once a file (a case's dispersion scales
    the truth's matrices): M_RB and M_A of the undispersed vehicle, the damping diagonal, the
    nominal M and D (what the filter and the robust laws know, never the truth), and its
    thruster layout's allocation matrix B and the pseudo-inverse of its actuated rows."""

    M_RB: np.ndarray
    M_A: np.ndarray
    D: np.ndarray
    Dq: np.ndarray
    M_nominal: np.ndarray
    D_nominal: np.ndarray
    theta_nominal: np.ndarray  # (12) of the nominal vehicle
    theta_v_nominal: np.ndarray  # (13)
    u_crit: float  # R1 of docs/robust.md, of the nominal vehicle
    B: np.ndarray
    B_pinv: np.ndarray
    B_pinv_held: np.ndarray  # (n, 2): R17's sway and pitch columns (zero where not held)

    @classmethod
    def of(cls, vm: VehicleModel) -> Known:
        M_RB, M_A = rigid_body_mass(vm), added_mass(vm)
        M, D = (1.0 + 0.0) * M_RB + (1.0 + 0.0) * M_A, damping(vm)  # mass_matrix(vm)'s bits
        # R1: above U = sqrt(z_g W / (m_w - m_u)) the Munk moment outgrows the restoring one
        u_crit = math.sqrt(restoring_scale(vm) / (M[2, 2] - M[0, 0]))
        theta, theta_v = true_predock_theta(M, D), true_docking_theta(M, D)
        B, pinv = allocation_matrix(vm.thrusters), np.linalg.pinv(actuated(vm.thrusters))
        held = np.zeros((B.shape[1], 2))
        if rows := held_rows(vm):  # R17 holds sway or pitch: those rows allocated too
            rows = sorted([*ACTUATED_ROWS, *rows])
            P = np.linalg.pinv(B[rows])
            pinv = P[:, [rows.index(r) for r in ACTUATED_ROWS]]
            for i, row in enumerate(HELD.values()):
                held[:, i] = P[:, rows.index(row)] if row in rows else 0.0
        Dq = np.array(vm.damping_quadratic)
        D_lin = np.array(vm.damping)
        return cls(M_RB, M_A, D_lin, Dq, M, D, theta, theta_v, u_crit, B, pinv, held)


_VEHICLES: dict[int, tuple[VehicleModel, Known]] = {}  # by the vehicle file's model
PACKING: dict[str, tuple[VehicleModel, Known]] = {}  # by vehicle.file, in one pack()


def vehicle(ref: str) -> tuple[VehicleModel, Known]:
    """The vehicle file's model and what packing needs of it, read once a pack."""
    if (held := PACKING.get(ref)) is not None:
        return held
    vm = vehicle_model(ref)  # one object while its file is unchanged
    held = _VEHICLES.get(id(vm))
    if held is None or held[0] is not vm:
        held = _VEHICLES[id(vm)] = (vm, Known.of(vm))
    PACKING[ref] = held
    return held


def pack_plugin(c: np.void, s: Scenario) -> None:
    """A plugin's constants: its parameters (its model's defaults where not given; a built-in's
    are packed from the case's own, sim.pack), where its state keeps the channels it declares,
    and the nominal vehicle (sim.core.hooks.NOMINAL), what any controller may know of it."""
    c["ctl_params"] = 0.0
    c["ctl_channels"] = -1
    declared = controllers.controllers().get(s.control.variant)
    for name, at in dict(declared.channels if declared else {}).items():
        c["ctl_channels"][..., list(CHANNELS_KEPT).index(name)] = at
    params = controllers.params_of(s.control.variant, s.control.params)
    if params is not None:
        values = controllers.flat(params)
        c["ctl_params"][: len(values)] = values
    vm, known = vehicle(s.vehicle.file)
    bounds = [getattr(vm.bounds, a) for a in ACTUATORS]
    nominal = [*np.diag(known.M_nominal), *known.D_nominal, *bounds, vm.mass_kg * vm.z_g_m]
    c["ctl_nominal"] = [*nominal, restoring_scale(vm)]
