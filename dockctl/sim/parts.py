"""The parts of a case's constants record (sim.core.layout.CONSTANTS), in model.md symbols: each
part writes its fields from the scenario fields it declares it reads (PARTS), and those of
COLUMNWISE are written so that the same lines write one case's record or, where the cases'
values are arrays (sim.pack.pack_columns), every case's columns at once."""

from __future__ import annotations

import functools
import math

import numpy as np

from dockctl.campaign import faults
from dockctl.campaign.propulsion import actuated, allocation_matrix
from dockctl.campaign.scenario import Scenario
from dockctl.campaign.vehicle import HELD, restoring_scale, supply_gains, thruster_limits
from dockctl.campaign.waves import platform_depth, water_depth
from dockctl.limits import DOCKING_PARAMS, PREDOCK_PARAMS
from dockctl.sim import similarity
from dockctl.sim.camera_parts import camera, outages
from dockctl.sim.core.layout import NAV_MODES, PLUGIN, STEP_MODES, VARIANTS
from dockctl.sim.core.vehicle import ACTUATORS, stacked, true_docking_theta, true_predock_theta
from dockctl.sim.nominal import pack_plugin
from dockctl.sim.nominal import vehicle as _vehicle
from dockctl.sim.timing import every, record_every, step_count

PAPER_INITIAL_CURRENT = (0.2, 0.2)  # v^_w(0) of the paper's step-1 run [m/s]


@functools.lru_cache(maxsize=64)
def _gate(p: float) -> tuple[float, float, float]:
    """The chi-square gates of USBL (2), DVL (3) and depth (1) innovations at probability p."""
    from scipy.stats import chi2  # only where a gate is asked (scipy.stats loads slowly)

    return tuple(float(chi2.ppf(p, dof)) for dof in (2, 3, 1))


def _each(f, x):
    """A math function of a number or of each of an array's: math's bits (numpy's own
    vectorised functions may differ from them in the last bit on some processors)."""
    if isinstance(x, np.ndarray):
        return np.array([f(v) for v in x.tolist()]).reshape(x.shape)
    return f(x)


def _scaled(error, matrix: np.ndarray) -> np.ndarray:
    """(1 + error) matrix, of a number or of each case's (N, ...)."""
    return np.asarray(1.0 + error)[(...,) + (None,) * matrix.ndim] * matrix


def _mission(c: np.void, s: Scenario) -> None:
    c["dt"] = s.dt
    c["n_steps"] = step_count(s.time_limit_s, s.dt)
    c["steps_mode"] = STEP_MODES[s.steps]
    c["predock_hold"] = s.predock_hold
    c["variant"] = VARIANTS.get(s.control.variant, PLUGIN)
    pf, depth = s.platform, platform_depth(s)
    c["platform"] = (pf.x, pf.y, depth)
    c["Z_r"] = pf.z_r
    c["z_dp"] = depth - pf.z_r
    n = s.noise
    c["nav_sigma"] = np.repeat([n.position_m, n.attitude_rad, n.velocity_mps, n.rate_radps], 3)
    ok = s.success
    c["eps_switch"], c["heading_tol"] = ok.eps_switch_m, ok.heading_tolerance_rad
    c["min_current"], c["settle"] = ok.min_current_mps, ok.settle_s
    c["max_offset"], c["max_speed"] = ok.landing_offset_m, ok.touchdown_speed_mps
    h = ok.max_horizontal_speed_mps
    c["max_hspeed"] = math.inf if h is None else h
    c["max_tilt"], c["blind_height"] = ok.tilt_rad, ok.blind_height_m
    c["lost_timeout"] = ok.lost_timeout_s
    c["max_attitude"] = math.inf if ok.max_attitude_rad is None else ok.max_attitude_rad
    c["record_every"] = record_every(s.record_rate_hz, s.dt, int(c["n_steps"]))


def _start(c: np.void, s: Scenario) -> None:
    """The initial state x(0), relative to the point above the platform."""
    pf, st = s.platform, s.start
    c["x0"][..., :3] = stacked(pf.x + st.x, pf.y + st.y, c["z_dp"] + st.depth_offset)
    c["x0"][..., 3:5] = 0.0
    c["x0"][..., 5] = _each(math.radians, st.heading_deg)
    c["x0"][..., 6:9] = stacked(st.u, st.v, st.w)


def _navigation(c: np.void, s: Scenario) -> None:
    """The navigation mode and, for the filtered one, its sensors and model (sec. 3)."""
    nav = s.navigation
    c["nav_mode"] = NAV_MODES[nav.mode]
    c["usbl_every"], c["usbl_sigma"] = every(nav.usbl.rate_hz, s.dt), nav.usbl.sigma_m
    c["usbl_delay"] = round(nav.usbl.latency_s / s.dt)  # below NAV_HISTORY (validated)
    c["dvl_every"], c["dvl_sigma"] = every(nav.dvl.rate_hz, s.dt), nav.dvl.sigma_mps
    c["depth_every"], c["depth_sigma"] = every(nav.depth.rate_hz, s.dt), nav.depth.sigma_m
    a = nav.ahrs
    c["ahrs_every"] = every(a.rate_hz, s.dt)
    c["ahrs_sigma"] = stacked(a.sigma_roll_pitch_rad, a.sigma_roll_pitch_rad, a.sigma_heading_rad)
    c["heading_bias_sigma"] = a.heading_bias_rad
    c["gyro_every"], c["gyro_sigma"] = every(nav.gyro.rate_hz, s.dt), nav.gyro.sigma_radps
    _, v = _vehicle(s.vehicle.file)
    M, D, Dq = v.M_nominal, v.D, v.Dq  # the filter knows the nominal vehicle only
    c["nav_m"] = (M[0, 0], M[1, 1], M[2, 2])
    c["nav_d"], c["nav_dq"] = (D[0], D[1], D[2]), (Dq[0], Dq[1], Dq[2])
    c["nav_q_current"] = nav.current_walk
    f = nav.filter  # its own tuning: the sensors' true noise above is drawn, not known
    c["kf_sigma"] = stacked(f.usbl_sigma_m, f.dvl_sigma_mps, f.depth_sigma_m)
    _failures(c, s)


def _failures(c: np.void, s: Scenario) -> None:
    """The sensors' dropouts and outliers and the filter's gate (sec. 3.1)."""
    nav = s.navigation
    for i, sensor in enumerate((nav.usbl, nav.dvl, nav.depth)):  # layout.USBL, DVL, DEPTH
        drop, out = sensor.dropout, sensor.outliers
        kind = ("usbl", "dvl", None)[i]  # a depth sensor has no outage fault
        c["drop_p"][..., i] = drop.probability
        windows = c["drop_windows"][..., i, :, :]
        c["n_drop_windows"][..., i] = outages(windows, drop.windows_s, s, kind)
        c["outlier_p"][..., i], c["outlier_size"][..., i] = out.probability, out.magnitude
    busy = (c["drop_p"] > 0).any(axis=-1) | (c["outlier_p"] > 0).any(axis=-1)
    c["fails_on"] = (nav.mode == "filtered") & busy
    p = nav.gate_probability
    c["gate"] = [math.inf] * 3 if p is None else _gate(p)


def _plant(c: np.void, s: Scenario) -> None:
    """The truth model (sec. 2), a case's dispersion of its vehicle file's."""
    v = s.vehicle
    vm, known = _vehicle(v.file)
    M = _scaled(v.mass_error, known.M_RB) + _scaled(v.added_mass_error, known.M_A)  # sec. 2
    c["M"], c["M_inv"] = M, np.linalg.inv(M)
    c["D"] = _scaled(v.damping_error, known.D)
    c["Dq"] = _scaled(v.damping_error, known.Dq)
    c["zg_W"] = restoring_scale(vm, v.mass_error)
    c["tau_max"] = [getattr(vm.bounds, a) for a in ACTUATORS]
    c["tau_held_max"] = [getattr(vm.bounds, name) or 0.0 for name in HELD]
    c["m_zg"] = vm.mass_kg * vm.z_g_m  # the nominal's: the law knows no dispersion
    c["zgW_nom"] = restoring_scale(vm)  # m z_g g for HOME-I, to the bit (z_b = 0)
    c["Dq_nom"] = known.Dq
    c["theta_true"] = true_predock_theta(M, c["D"])
    c["theta_v_true"] = true_docking_theta(M, c["D"])


def _initial(truth: np.ndarray, absolute, errors, params: tuple[str, ...]) -> np.ndarray:
    """Initial estimates: truth * (1 + error) where an error is given, else the absolute value."""
    given = stacked(*(getattr(absolute, p) for p in params)).astype(float)
    out = np.broadcast_to(given, truth.shape).copy()
    for i, p in enumerate(params):
        if (err := getattr(errors, p)) is not None:
            out[..., i] = truth[..., i] * (1.0 + err)
    return out


def _estimates(c: np.void, s: Scenario) -> None:
    e = s.estimates
    c["theta0"] = _initial(c["theta_true"], e.predock, e.predock_error, PREDOCK_PARAMS)
    c["theta_v0"] = _initial(c["theta_v_true"], e.docking, e.docking_error, DOCKING_PARAMS)
    if s.control.gains == "auto":
        similarity.scale_estimates(c, s)
    if s.observer.initial_current is not None:
        c["v_w0"] = s.observer.initial_current
    else:  # a step-2-only mission assumes that step 1 has converged
        c["v_w0"] = c["v_c_n"][..., :2] if s.steps == "docking" else PAPER_INITIAL_CURRENT


def _thrusters(c: np.void, s: Scenario) -> None:
    """The thruster layout's allocation matrix, its pseudo-inverse and limits (sec. 2.2)."""
    p = s.propulsion
    vm, known = _vehicle(s.vehicle.file)
    layout = p.thrusters or vm.thrusters
    n = len(layout)
    for name in ("thr_B", "thr_pinv", "thr_fwd", "thr_rev", "thr_deadband", "thr_eff"):
        c[name] = 0.0  # beyond n: a record copied from another case's may hold its thrusters
    c["thr_on"], c["n_thr"] = p.model == "thrusters", n
    own = p.thrusters is not None  # a layout of the scenario's own, not the vehicle file's
    c["thr_B"][..., :n] = allocation_matrix(layout) if own else known.B
    c["thr_pinv"][..., :n, :] = np.linalg.pinv(actuated(layout)) if own else known.B_pinv
    c["thr_pinv_held"] = 0.0
    if not own:
        c["thr_pinv_held"][..., :n, :] = known.B_pinv_held
    limits = [(t.max_forward_n, t.max_reverse_n) for t in layout] if own else thruster_limits(vm)
    for j, (t, (fwd, rev)) in enumerate(zip(layout, limits, strict=True)):
        c["thr_fwd"][..., j] = fwd
        c["thr_rev"][..., j] = rev or p.reverse_fraction * fwd
        c["thr_deadband"][..., j] = p.deadband_fraction * fwd
        c["thr_eff"][..., j] = t.efficiency
    c["thr_supply"] = stacked(*((1.0, 1.0) if own else supply_gains(vm, p.supply_voltage_v)))
    c["thr_tau"] = p.time_constant_s
    fault = faults.window(s.faults, "thruster")
    c["fault_thr"] = -1 if fault is None else s.faults.thruster.thruster - 1
    c["fault_eff"], c["fault_window"] = s.faults.thruster.efficiency, stacked(*fault or (0.0, 0.0))


def _current(c: np.void, s: Scenario) -> None:
    """The current's mean and its variation in time and with height (model.md sec. 2.1)."""
    cur = s.current
    psi_w = _each(math.radians, cur.direction_deg)
    U = cur.speed
    c["v_c_n"] = stacked(U * _each(math.cos, psi_w), U * _each(math.sin, psi_w), 0.0)
    var, prof, step = cur.variation, cur.profile, cur.step
    c["cur_mean"] = stacked(cur.speed, psi_w)
    c["cur_tau"] = var.tau_s
    c["cur_sigma"] = stacked(
        var.sigma_mps + var.sigma_fraction * cur.speed,
        _each(math.radians, var.sigma_direction_deg),
    )
    c["cur_step_t"] = math.inf if step.time_s is None else step.time_s
    c["cur_step"] = stacked(step.speed_change_mps, _each(math.radians, step.direction_change_deg))
    c["cur_exponent"] = prof.exponent if prof.kind == "power_law" else 0.0
    c["cur_h"] = stacked(prof.reference_height_m, prof.platform_height_m)
    c["cur_varies"] = (
        (c["cur_sigma"][..., 0] > 0)
        | (np.asarray(var.sigma_direction_deg) > 0)
        | (step.time_s is not None or prof.kind != "uniform")
    )


def _waves(c: np.void, s: Scenario) -> None:
    """The sea's spectrum and water depth (sec. 2.3); its components are drawn per case
    from the case's seed (sim.waves)."""
    w = s.waves
    hs, tp = w.height_period
    c["wave_n"] = w.components if hs > 0 else 0
    c["wave_h"] = water_depth(s)
    c["wave_every"] = max(1, round(1.0 / (w.update_hz * s.dt)))
    direction = math.radians(w.direction_deg)
    c["wave_sea"] = (hs, tp, w.peak_enhancement, direction, w.spreading_s)


def _auto(s: Scenario) -> dict | None:
    """control.gains: auto's factors for the case's vehicle (sim.similarity), or None."""
    return similarity.factors(s.vehicle.file) if s.control.gains == "auto" else None


def _gains(c: np.void, s: Scenario) -> None:
    o, k1, k2, f = s.observer, s.predock, s.docking, _auto(s)
    for name in ("k_ox1", "k_oy1", "k_ox2", "k_oy2"):
        c[name] = getattr(o, name)
    for name in ("k_u", "k_r", "k_tu", "k_tr", "k_z", "k_w", "k_phi", "k_p"):
        c[name] = similarity.scaled(f, "predock", name, getattr(k1, name))
    for name in ("k_eu", "k_ev", "k_ew", "k_tu2", "k_tw", "k_tp", "w_0", "k_psi", "k_rr"):
        c[name] = similarity.scaled(f, "docking", name, getattr(k2, name))
    c["Gamma"], c["Gamma_v"] = k1.adaptation, k2.adaptation
    if f is not None:  # each adaptation gain with its parameter's magnitude
        theta, theta_v = similarity.parameter_ratios(s.vehicle.file)
        c["Gamma"], c["Gamma_v"] = c["Gamma"] * np.abs(theta), c["Gamma_v"] * np.abs(theta_v)
    _robust(c, s)


def _robust(c: np.void, s: Scenario) -> None:
    """The robust variant's parameters (docs/robust.md), from the nominal vehicle: a
    controller knows the nominal model, never the truth."""
    r = s.control
    _, known = _vehicle(s.vehicle.file)
    u_crit = similarity.pack_held(c, s, known.u_crit)  # R17, and R8's gain beside it
    c["u_max"] = r.surge_limit * u_crit
    c["u_quiet"] = (r.surge_limit_quiet or r.surge_limit) * u_crit
    c["omega_f"], c["eps_floor"] = r.command_filter_rad_s, r.eps_floor_m
    c["eps_near"], c["hold_time"] = r.near_distance_m, r.hold_time_s
    c["k_x"], c["k_i"], c["k_lat"], c["k_hold"] = r.k_x, r.k_i, r.k_lat, r.k_hold
    c["alpha_r_max"] = r.max_yaw_rate_rad_s
    c["track_current"] = r.track_current
    c["max_attempts"] = r.max_attempts if s.control.variant != "paper" else 1
    wait = math.inf if r.search_after_s is None else r.search_after_s
    c["search"] = stacked(wait, r.search_step_m, r.search_floor_m)
    c["abort_height"] = r.abort_height_m
    c["abort_offset"] = math.inf if r.abort_offset_m is None else r.abort_offset_m
    c["abort_tilt"] = math.inf if r.abort_tilt_rad is None else r.abort_tilt_rad
    lo, hi = r.estimate_bounds
    for name, theta in (("theta", known.theta_nominal), ("theta_v", known.theta_v_nominal)):
        a, b = lo * theta, hi * theta  # m_uv and m_vw have a sign: keep the interval ordered
        c[f"{name}_lo"], c[f"{name}_hi"] = np.minimum(a, b), np.maximum(a, b)
    c["h_floor"], c["level_height"] = r.h_floor_m, r.level_height_m
    c["phi_max"], c["k_roll"] = r.max_roll_rad, r.k_roll
    c["switch_r_max"] = r.switch_max_yaw_rate_rad_s
    c["switch_v_max"] = r.switch_max_lateral_speed_mps
    c["switch_eps_max"] = r.switch_max_eps_m
    c["k_crab"] = stacked(r.k_lat_docking, r.crab_lead_s)
    pitch = r.descent_pitch_rad
    c["munk_uw"] = math.inf if pitch is None else u_crit**2 * _each(math.sin, pitch)
    # R9 is the robust variant's: the paper's laws, and a plugin's, take the observer's
    c["current_from_filter"] = r.current_estimate == "filter" and r.variant == "robust"
    c["cur_smooth_tau"] = r.weak_current_smoothing_s
    g = r.touchdown_gate
    height = 0.0 if g.height_m is None else g.height_m  # 0: no gate
    uw_max = u_crit**2 * _each(math.sin, g.pitch_rad)  # R13's bound at the gate's pitch
    c["td_gate"] = stacked(height, g.offset_m, g.speed_mps, g.averaging_s, g.descent_mps, uw_max)
    if s.control.variant == "robust" and r.touchdown_speed_mps is not None:
        c["w_0"] = r.touchdown_speed_mps  # R8: law (31)'s w_0, the paper's gain, left alone
    c["switch_wait"] = math.inf if r.switch_wait_s is None else r.switch_wait_s


def _pixel_noise(c: np.void, s: Scenario) -> None:
    c["pixel_noise"] = s.camera.pixel_noise_px  # apart: the camera's field most often drawn


# The parts of a record, in order, and every scenario field each one reads: a path, or a
# section but one of its fields ("camera!pixel_noise_px"); a part that reads another's
# constants reads that one's fields too (_estimates starts from the truth's).
PARTS = (
    (
        _mission,
        (
            "dt",
            "time_limit_s",
            "steps",
            "predock_hold",
            "control.variant",
            "platform",
            "site",
            "current.profile.platform_height_m",
            "noise",
            "success",
            "record_rate_hz",
        ),
    ),
    (_start, ("platform", "site", "current.profile.platform_height_m", "start")),
    (_navigation, ("navigation", "dt", "vehicle.file", "faults")),
    (_plant, ("vehicle",)),
    (_thrusters, ("propulsion", "vehicle.file", "faults")),
    (_current, ("current",)),
    (_waves, ("waves", "site", "platform", "current.profile.platform_height_m", "dt")),
    (_estimates, ("estimates", "observer", "steps", "vehicle", "current", "control.gains")),
    (_gains, ("observer", "predock", "docking", "control", "vehicle.file")),
    (pack_plugin, ("control.variant", "control.params", "vehicle.file")),
    (camera, ("camera!pixel_noise_px", "water", "dt", "faults")),
    (_pixel_noise, ("camera.pixel_noise_px",)),
)


# the parts written so that the same lines pack a record or every case's columns at once
# (a field indexed along its last axes, math by _each, tuples by stacked, no `if` on a value)
COLUMNWISE = frozenset(
    {_start, _navigation, _plant, _thrusters, _current, _estimates, _gains, _pixel_noise}
)
