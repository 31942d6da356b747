"""The shipped vehicles beyond HOME-I (model.md sec. 2.4): each file against what its source
reports open loop, the quadratic damping and the thrust curve the plant gained for them, and
the checks a vehicle file passes."""

import json

import numpy as np
import pytest
from commands import dockctl

from dockctl.campaign.scenario import Scenario
from dockctl.campaign.vehicle import SHIPPED, mass_matrix, restoring_scale, vehicle_model
from dockctl.sim.core.plant import kinetic_energy, rhs, rk4_step
from dockctl.sim.core.thrusters import supplied
from dockctl.sim.pack import pack

KGF = 9.80665
HEAVY, REX = vehicle_model("bluerov2_heavy"), vehicle_model("rexrov2")


def _constants(file: str, **scenario):
    return pack([Scenario(vehicle={"file": file}, **scenario)])[0]


def _steady(c, tau: np.ndarray, seconds: float = 40.0, dt: float = 0.01) -> np.ndarray:
    """The state after holding tau from rest in still water."""
    x, out, ws, v_c = np.zeros(12), np.empty(12), np.empty((6, 12)), np.zeros(3)
    for _ in range(int(seconds / dt)):
        rk4_step(x, tau, v_c, c, dt, ws, out)
        x[:] = out
    return x


@pytest.mark.parametrize(
    "axis, force, speed",
    [(0, 85.0, 0.72), (2, 4 * 85.0 / (4 * np.cos(np.pi / 4)), 0.71)],
    ids=["surge", "heave"],
)
def test_bluerov2_heavy_reaches_von_benzon_s_top_speeds(axis, force, speed):
    """Table 4 of von Benzon et al. 2022: 85 N of surge (four thrusters at 45 degrees) and
    the four vertical thrusters' 120 N of heave give 0.72 and 0.71 m/s; the plant, from rest,
    settles within 3% of both."""
    tau = np.zeros(6)
    tau[axis] = force
    x = _steady(_constants("bluerov2_heavy"), tau)
    assert x[6 + axis] == pytest.approx(speed, rel=0.03)
    assert abs(x[4]) < 1e-9 and abs(x[3]) < 1e-9  # no pitch or roll from a pure force


def test_quadratic_damping_grows_with_the_square_of_the_speed():
    c = _constants("bluerov2_heavy")
    for speed in (0.2, 0.4, 0.8):
        x, out = np.zeros(12), np.empty(12)
        x[7] = speed  # sway: no linear damping in the file, 217 N s^2/m^2 quadratic
        rhs(x, np.zeros(6), np.zeros(3), c, out)
        force = (mass_matrix(HEAVY) @ out[6:])[1]
        assert force == pytest.approx(-217.0 * speed**2, rel=1e-12)


def test_the_quadratic_damping_only_takes_energy_out():
    c = _constants("rexrov2")
    x = np.zeros(12)
    x[6:] = [0.5, -0.3, 0.2, 0.1, -0.1, 0.2]
    out, ws, energy = np.empty(12), np.empty((6, 12)), []
    for _ in range(400):
        rk4_step(x, np.zeros(6), np.zeros(3), c, 0.01, ws, out)
        x[:] = out
        energy.append(kinetic_energy(c["M"], x[6:]) + restoring_energy(REX, x))
    assert np.all(np.diff(energy) < 0)


def restoring_energy(v, x) -> float:
    """The potential of g(eta): (z_g - z_b) W (1 - cos(phi) cos(theta))."""
    return restoring_scale(v) * (1.0 - np.cos(x[3]) * np.cos(x[4]))


def test_the_t200_curve_is_blue_robotics_and_linear_between_its_voltages():
    """The specifications' maxima at 12, 16 and 20 V; between them the thrust is linear in the
    voltage: at 14 V that gives 4.48 / 3.51 kgf, against the performance data's 4.52 / 3.52
    (held out of the file)."""
    curve = HEAVY.thrust_curve
    for volts, fwd, rev in ((12, 3.71, 2.92), (16, 5.25, 4.10), (20, 6.70, 5.05)):
        assert curve.limits(volts) == pytest.approx((fwd * KGF, rev * KGF), rel=1e-3)
    fwd, rev = curve.limits(14.0)
    assert fwd / KGF == pytest.approx(4.52, rel=0.015) and rev / KGF == pytest.approx(
        3.52, rel=0.01
    )


def test_a_flat_battery_delivers_less_of_what_the_allocation_asks():
    """At 12 V in place of the rated 14.8 V, each thruster delivers the curve's 12 V share of
    what it was allocated, forward and reverse apart; at the rated voltage, all of it."""
    rated = _constants("bluerov2_heavy", propulsion={"model": "thrusters"})
    flat = _constants("bluerov2_heavy", propulsion={"model": "thrusters", "supply_voltage_v": 12.0})
    f0, r0 = HEAVY.thrust_curve.limits(14.8)
    assert tuple(rated["thr_fwd"][:8]) == (f0,) * 8 and tuple(rated["thr_rev"][:8]) == (r0,) * 8
    assert supplied(rated, 20.0) == 20.0 and supplied(rated, -20.0) == -20.0
    assert supplied(flat, 20.0) == pytest.approx(20.0 * 3.71 * KGF / f0, rel=1e-3)
    assert supplied(flat, -20.0) == pytest.approx(-20.0 * 2.92 * KGF / r0, rel=1e-3)


def test_rexrov2_is_the_description_s_vehicle_in_dockctl_s_frame():
    """The description's added mass (x fore, y port, z up) is T M_A T of the file's, to its
    one asymmetric entry; its centre of buoyancy 0.3 m above the centre of gravity gives a
    roll period of 2 pi sqrt((I_x + K_pdot) / (0.3 W))."""
    source = np.array(
        [
            [779.79, -6.8773, -103.32, 8.5426, -165.54, -7.8033],
            [-6.8773, 1222, 51.29, 409.44, -5.8488, 62.726],
            [-103.32, 51.29, 3659.9, 6.1112, -386.42, 10.774],
            [8.5426, 409.44, 6.1112, 534.9, -10.027, 21.019],
            [-165.54, -5.8488, -386.42, -10.027, 842.69, -1.1162],
            [-7.8033, 62.726, 10.775, 21.019, -1.1162, 224.32],
        ]
    )
    T = np.diag([1.0, -1, -1, 1, -1, -1])
    np.testing.assert_allclose(T @ np.array(REX.added_mass) @ T, source, atol=5e-4)
    doc = json.loads(dockctl("vehicle", "rexrov2", "--json").stdout)
    W = 1862.87 * 9.81
    period = 2 * np.pi * np.sqrt((525.39 + 534.9) / (0.3 * W))
    assert doc["natural"]["roll"]["period_s"] == pytest.approx(period, rel=1e-12)
    # six 1540 N thrusters: surge from the two stern ones at 25 degrees, 2 x 1540 cos 25
    assert doc["axes"]["surge"]["thrusters"][0] >= 2 * 1540 * np.cos(np.radians(25)) - 1e-6


def test_dockctl_vehicle_gives_each_shipped_vehicle_s_top_speeds():
    """Top speeds where D u + D_q u^2 takes the envelope: BlueROV2 Heavy's four horizontal
    T200s at 14.8 V give (46.9 + 36.6) N x 2 cos 45 degrees of surge."""
    doc = json.loads(dockctl("vehicle", "bluerov2_heavy", "--json").stdout)
    f, r = HEAVY.thrust_curve.limits(14.8)
    surge = 2 * (f + r) * np.cos(np.pi / 4)
    assert doc["axes"]["surge"]["thrusters"] == pytest.approx([surge, surge], rel=1e-6)
    u = doc["axes"]["surge"]["top_speed"]["thrusters"][0]
    assert 13.7 * u + 141.0 * u * u == pytest.approx(surge, rel=1e-9)
    # R17's axes with every other row at zero: sway as surge, by symmetry; pitch from the four
    # vertical thrusters on their 0.12 m arms, two up and two down, the reverse limit binding
    held = doc["held"]
    assert held["sway"]["thrusters"] == pytest.approx([surge, surge], rel=1e-6)
    assert held["pitch"]["thrusters"] == pytest.approx([4 * 0.12 * r] * 2, rel=1e-6)
    text = dockctl("vehicle", "bluerov2_heavy").stdout
    assert "U_crit (R1, where the Munk moment outgrows the restoring one): 0.328 m/s" in text
    assert "pitch    17.6 N m      17.6 / 17.6   N m           held beside the laws (R17)" in text


@pytest.mark.parametrize(
    "edit, problem",
    [
        (
            ("z_b_m: -0.01", "z_b_m: 0.02"),
            ":17:8: z_g_m: the centre of gravity (0 m) must lie "
            "below the centre of buoyancy (z_b_m 0.02 m) for the restoring moment to right it",
        ),
        (
            ("damping: [13.7, 0.0,", "damping: [13.7, -1.0,"),
            ":27:17: damping[1]: must not be negative, not -1",
        ),
        (
            ("damping_quadratic: [141.0, 217.0,", "damping_quadratic: [141.0, 0.0,"),
            ":27:17: damping[1]: axis 1 has neither linear nor quadratic damping",
        ),
        (
            ("direction: [0.0, 0.0, -1.0]}", "direction: [1.0, 0.0, 0.0]}"),
            ":44:3: thrusters: the layout cannot produce heave or roll",
        ),
        (
            ("  - [6.36, 0.0,", "  - [-30.0, 0.0,"),
            ":21:3: added_mass: M_A is not positive definite (its least eigenvalue is -30)",
        ),
    ],
    ids=["top-heavy", "negative", "undamped", "no-heave", "indefinite"],
)
def test_a_broken_copy_of_a_shipped_vehicle_is_a_located_exit_2(tmp_path, edit, problem):
    broken = tmp_path / "broken.yaml"
    broken.write_text((SHIPPED / "bluerov2_heavy.yaml").read_text().replace(*edit))
    r = dockctl("vehicle", broken)
    assert (r.returncode, r.stdout, r.stderr) == (2, "", f"{broken}{problem}\n")
