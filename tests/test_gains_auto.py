"""Gains that follow the vehicle (control.gains: auto, docs/robust.md) and R17's held sway and
pitch: the rule by hand on the shipped vehicles, the identity on HOME-I to the byte, the
laws' known quadratic drag, and the held axes at work in a mission."""

import math

import numpy as np
import pytest
from commands import dockctl, refused, write

import dockctl as api
from dockctl.campaign.cases import Cases
from dockctl.campaign.scenario import Scenario
from dockctl.campaign.vehicle import SHIPPED, restoring_scale, top_speed, vehicle_model
from dockctl.sim.core import predock
from dockctl.sim.mission import simulate
from dockctl.sim.pack import pack

AT_SEA = SHIPPED.parent / "scenarios" / "at_sea.yaml"


def _at_sea(index: int, **sets) -> Scenario:
    c = api.load(AT_SEA, set=[f"{k}={v}" for k, v in sets.items()])
    cases = Cases(c.model)
    return cases.scenario(cases[index])


def test_auto_is_the_identity_on_home_i():
    """Every ratio of the rule is 1.0 on HOME-I: an at-sea case packs to the same bytes."""
    for i in (0, 7):
        auto, explicit = _at_sea(i, **{"control.gains": "auto"}), _at_sea(i)
        assert auto.control.gains == "auto" and explicit.control.gains == "explicit"
        assert pack([auto])[0].tobytes() == pack([explicit])[0].tobytes()


def test_rexrov2_s_gains_keep_home_i_s_bandwidths_slowed_by_its_envelope():
    """Surge: k_tu x mu_u rho_u with m_u = 1862.87 + 779.79 kg against HOME-I's 21 kg, and
    rho_u = (3190 N / m_u) / (60 N / 21 kg); the kinematic gains stay; Gamma with |theta|."""
    s = Scenario(vehicle={"file": "rexrov2"}, control={"gains": "auto", "variant": "robust"})
    c = pack([s])[0]
    m_u = 1862.87 + 779.79
    mu, rho = m_u / 21.0, (3190.0 / m_u) / (60.0 / 21.0)
    assert c["k_tu"] == pytest.approx(50.0 * mu * rho, rel=1e-12)
    m_w = 1862.87 + 3659.9
    mu_w, rho_w = m_w / 29.0, (4333.0 / m_w) / (60.0 / 29.0)
    assert c["k_z"] == pytest.approx(40.0 * mu_w * rho_w**2, rel=1e-12)
    assert (c["k_u"], c["k_eu"], c["k_x"]) == (0.1, 0.7, 0.1)
    assert c["Gamma"][0] == pytest.approx(200.0 * m_u / 21.0, rel=1e-12)  # theta_1 = m_u


def test_bluerov2_s_pitch_hold_lifts_u_crit_to_twice_its_top_speed():
    """R17 under auto: k = (m_w - m_u) (2 u_top)^2 - (z_g - z_b) W, U_crit then
    sqrt(((z_g - z_b) W + k) / (m_w - m_u)) = 2 u_top, and R1's surge bound with it."""
    v = vehicle_model("bluerov2_heavy")
    c = pack([Scenario(vehicle={"file": "bluerov2_heavy"}, control={"gains": "auto"})])[0]
    u_top = top_speed(118.0, 13.7, 141.0)
    dm = 18.68 - 6.36  # m_w - m_u: the rigid body's mass cancels
    k = dm * (2 * u_top) ** 2 - restoring_scale(v)
    assert c["k_pitch"][0] == pytest.approx(k, rel=1e-12)
    ratio = 0.7  # damping ratio with M_qq = I_y + M_qdot
    damping = 2 * ratio * math.sqrt((k + restoring_scale(v)) * (0.23 + 0.135)) - 0.8
    assert c["k_pitch"][1] == pytest.approx(damping, rel=1e-12)
    assert c["u_max"] == pytest.approx(0.75 * 2 * u_top, rel=1e-12)
    sway = (13.5 + 7.12) / ((15.0 + 18.0) / 20.0)  # HOME-I's m_v / d_v, sway damping 0
    assert c["k_sway"] == pytest.approx(sway, rel=1e-12) and c["k_sway_offset"] == 0.3


def test_the_laws_add_the_known_quadratic_drag():
    """Law (25)'s tau_u carries D_q |u_r| u_r of the nominal vehicle beside the adapted d_u."""
    c = pack([Scenario(vehicle={"file": "bluerov2_heavy"})])[0]
    theta, dot = np.zeros(6), np.zeros(6)
    args = (0.0, 0.0, -0.4, 0.0, 0.2, 0.0, 0.0, 2.0, 0.0, c, dot)
    tau_u, tau_r = predock.dynamic_law(theta, *args)
    assert tau_u == pytest.approx(-141.0 * 0.4 * 0.4, rel=1e-12)
    assert tau_r == pytest.approx(1.5 * 0.2 * 0.2, rel=1e-12)


@pytest.mark.parametrize("gains, docked", [("auto", True), ("explicit", False)])
def test_bluerov2_docks_against_a_current_beyond_its_u_crit_only_with_its_pitch_held(gains, docked):
    """0.5 m/s of current, above BlueROV2's U_crit of 0.33 m/s: with HOME-I's gains R1 keeps
    its surge below 0.28 m/s and it cannot reach the target; with auto's R17 it docks level."""
    s = Scenario(
        vehicle={"file": "bluerov2_heavy"},
        current={"speed": 0.5, "direction_deg": 180.0},
        start={"x": -6.0},
        control={"variant": "robust", "gains": gains},
        time_limit_s=150.0,
    )
    r = simulate([s])[0]
    assert r.success is docked, r.outcome
    if docked:
        assert r.max_pitch_rad < 0.1 and r.landing_offset_m < 0.05


def test_a_held_axis_needs_its_bound_and_a_bound_its_thrusters(tmp_path):
    f = write(tmp_path, "name: v\nbase:\n  control: {k_sway: 5}\n")
    assert refused(f) == (
        f"{f}:3:21: base.control.k_sway: the vehicle file gives no bounds.tau_v, so its "
        "thrusters hold nothing"
    )
    broken = tmp_path / "pitching.yaml"
    text = (SHIPPED / "home_i.yaml").read_text()
    broken.write_text(text.replace("tau_r: 10.0}", "tau_r: 10.0, tau_q: 5.0}"))
    r = dockctl("vehicle", broken)
    assert (r.returncode, r.stderr) == (
        2,
        f"{broken}:21:9: bounds: tau_q is given but the thrusters cannot produce it\n",
    )


def test_under_a_weak_current_sway_steers_bluerov2_onto_a_target_abeam():
    """at_sea's case 34 (0.08 m/s): BlueROV2 passed the target and held it abeam, 0.4 m off,
    until the time limit, while its sway was damped against the water; R17 steers sway onto
    the target in step 1 too, and it docks."""
    s = _at_sea(34, **{"vehicle.file": "bluerov2_heavy", "control.gains": "auto"})
    assert s.current.speed < 0.1
    r = simulate([s], seeds=[Cases(api.load(AT_SEA).model).seed(34)])[0]
    assert r.success, r.outcome
