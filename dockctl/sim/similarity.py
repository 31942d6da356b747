"""control.gains: auto (docs/robust.md, "Gains that follow the vehicle"): the gains a scenario
gives are read as a design for HOME-I, and each is scaled to the vehicle so that its loop
keeps the bandwidth and the damping ratio it has on HOME-I, slowed where the vehicle's thrust
envelope accelerates its axis less than HOME-I's does.

For an axis a (surge u, sway v, heave w, roll p, yaw r) with total inertia m_a (M's diagonal)
and bound F_a, the mass ratio mu_a = m_a / m_a(HOME-I) and the agility ratio
rho_a = min(1, (F_a / m_a) / (F_a / m_a)(HOME-I)). A gain in 1/s (a kinematic or outer loop)
stays, but step 2's descent gain, slowed by the roll loop's rho_p; a damping gain in N s/m is
scaled by mu_a rho_a (m omega); a stiffness in N/m by mu_a rho_a^2 (m omega^2, the damping
ratio kept); a roll stiffness against
the restoring moment by the ratio of (z_g - z_b) W; an adaptation gain and an initial
estimate by the ratio of their parameter's nominal value. Every ratio is 1.0 on HOME-I, so
its gains are its own, bit for bit.
"""

from __future__ import annotations

import math

import numpy as np

from dockctl.campaign.vehicle import DEFAULT, VehicleModel, restoring_scale, top_speed
from dockctl.limits import DOCKING_PARAMS, PREDOCK_PARAMS
from dockctl.sim.core.vehicle import stacked
from dockctl.sim.nominal import Known, vehicle

_AXIS = {"u": 0, "v": 1, "w": 2, "p": 3, "r": 5}  # of M
_BOUND = {"u": "tau_u", "v": "tau_u", "w": "tau_w", "p": "tau_p", "r": "tau_r"}

# each scaled gain: (section, field) -> (rule, axis); the kinematic gains (k_u, k_r, k_eu, k_ev,
# R3's and R5's) are not here: they set how the mission's geometry is flown, and stay
RULES: dict[tuple[str, str], tuple[str, str]] = {
    ("predock", "k_tu"): ("damping", "u"),
    ("predock", "k_tr"): ("damping", "r"),
    ("predock", "k_z"): ("stiffness", "w"),
    ("predock", "k_w"): ("damping", "w"),
    ("predock", "k_phi"): ("restoring", "p"),
    ("predock", "k_p"): ("damping", "p"),
    ("docking", "k_ew"): ("slow", "p"),
    ("docking", "k_tu2"): ("damping", "u"),
    ("docking", "k_tw"): ("damping", "w"),
    ("docking", "k_tp"): ("damping", "p"),
    ("docking", "k_psi"): ("stiffness", "r"),
    ("docking", "k_rr"): ("damping", "r"),
}


def _ratios(vm: VehicleModel, known: Known) -> dict[str, dict[str, float]]:
    """mu_a and rho_a of each axis, and the restoring moment's ratio."""
    hv, hk = vehicle(DEFAULT)
    mu, rho = {}, {}
    for a, i in _AXIS.items():
        m, m_h = known.M_nominal[i, i], hk.M_nominal[i, i]
        F, F_h = getattr(vm.bounds, _BOUND[a]), getattr(hv.bounds, _BOUND[a])
        mu[a] = m / m_h
        rho[a] = min(1.0, (F / m) / (F_h / m_h))
    return {"mu": mu, "rho": rho, "restoring": restoring_scale(vm) / restoring_scale(hv)}


def factors(ref: str) -> dict[tuple[str, str], float]:
    """Each scaled gain's factor for the vehicle a (resolved) vehicle.file names."""
    vm, known = vehicle(ref)
    r = _ratios(vm, known)
    mu, rho = r["mu"], r["rho"]
    rule = {
        "slow": lambda a: rho[a],
        "damping": lambda a: mu[a] * rho[a],
        "stiffness": lambda a: mu[a] * rho[a] * rho[a],
        "restoring": lambda a: r["restoring"],
    }
    return {path: rule[kind](axis) for path, (kind, axis) in RULES.items()}


def parameter_ratios(ref: str) -> tuple[np.ndarray, np.ndarray]:
    """theta / theta(HOME-I) of the nominal reduced models (12) and (13), signed: the scale of
    an initial estimate, and in magnitude of its adaptation gain."""
    _, known = vehicle(ref)
    _, hk = vehicle(DEFAULT)
    return known.theta_nominal / hk.theta_nominal, known.theta_v_nominal / hk.theta_v_nominal


def scaled(f: dict | None, section: str, name: str, value):
    """value, scaled by its rule where f (factors) is given and one applies."""
    return value if f is None or (k := f.get((section, name))) is None else value * k


PITCH_SPEED_MARGIN = 2.0  # R17's U_crit over the top surge speed
PITCH_ZETA = 0.7  # its damping ratio
PITCH_TILT = 0.1  # the pitch at which its stiffness asks the whole bound [rad]


def pitch_gains(ref: str) -> tuple[float, float]:
    """R17 under auto: the stiffness that lifts U_crit to twice the top surge speed (the
    restoring moment's own part counted), within what the pitch bound gives at 0.1 rad, and
    the damping for a ratio of 0.7 with the pitch inertia; none for a vehicle without a bound."""
    vm, known = vehicle(ref)
    if vm.bounds.tau_q is None:
        return 0.0, 0.0
    M, zgW = known.M_nominal, restoring_scale(vm)
    u_top = top_speed(vm.bounds.tau_u, vm.damping[0], vm.damping_quadratic[0])
    stiffness = (M[2, 2] - M[0, 0]) * (PITCH_SPEED_MARGIN * u_top) ** 2
    k = min(max(stiffness - zgW, 0.0), vm.bounds.tau_q / PITCH_TILT)
    k_q = max(2.0 * PITCH_ZETA * math.sqrt((zgW + k) * M[4, 4]) - known.D_nominal[4], 0.0)
    return k, k_q


def held_u_crit(ref: str, k_pitch):
    """R1's U_crit with R17's stiffness beside the restoring moment's."""
    vm, known = vehicle(ref)
    M = known.M_nominal
    return np.sqrt((restoring_scale(vm) + k_pitch) / (M[2, 2] - M[0, 0]))


SWAY_OFFSET_GAIN = 0.3  # R17 under auto: step 2's sway speed demand per lateral offset [1/s]


def sway_gains(ref: str) -> tuple[float, float]:
    """R17 under auto: the sway damping that gives the vehicle HOME-I's sway time constant
    m_v / d_v (1.65 s), the damping the laws' underactuated design leans on, and step 2's
    offset gain; none for a vehicle without a sway bound."""
    vm, known = vehicle(ref)
    if vm.bounds.tau_v is None:
        return 0.0, 0.0
    _, hk = vehicle(DEFAULT)
    T = hk.M_nominal[1, 1] / hk.D_nominal[1]
    return max(known.M_nominal[1, 1] / T - known.D_nominal[1], 0.0), SWAY_OFFSET_GAIN


def pack_held(c: np.void, s, u_crit: float) -> float:
    """R17's gains into the record c (the scenario's, or the rule's under auto), with R8's roll
    steering, which stands down under auto where sway steers the offset (the roll turns the
    camera more than it moves a vehicle whose tilted heave thrust is small); U_crit of R1 and
    R13 with a held pitch's stiffness beside the restoring moment's."""
    r, ref = s.control, s.vehicle.file
    auto = r.gains == "auto"
    k_pitch = pitch_gains(ref) if auto else (r.k_pitch, r.k_pitch_rate)
    c["k_pitch"] = stacked(*k_pitch)
    sway = sway_gains(ref) if auto else (r.k_sway, r.k_sway_offset)
    c["k_sway"], c["k_sway_offset"] = sway
    c["k_roll_lat"] = 0.0 if auto and sway[1] != 0 else r.k_roll_lateral
    k = np.asarray(k_pitch[0])  # each case's, where it is drawn
    return np.where(k == 0, u_crit, held_u_crit(ref, k))


def scale_estimates(c: np.void, s) -> None:
    """Under auto, the initial estimates given as values (HOME-I's guesses) scaled as HOME-I's
    parameters are to the vehicle's; those given as relative errors are of the truth already."""
    theta, theta_v = parameter_ratios(s.vehicle.file)
    e = s.estimates
    for name, errors, ratio, params in (
        ("theta0", e.predock_error, theta, PREDOCK_PARAMS),
        ("theta_v0", e.docking_error, theta_v, DOCKING_PARAMS),
    ):
        for i, p in enumerate(params):
            if getattr(errors, p) is None:
                c[name][..., i] = c[name][..., i] * ratio[i]
