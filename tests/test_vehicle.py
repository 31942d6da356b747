"""The vehicle as a data file (model.md sec. 2): HOME-I's matrices from vehicles/home_i.yaml,
any vehicle file simulated, and a file that is not a vehicle refused with located errors."""

import json

import numpy as np
import pytest
import yaml
from commands import dockctl, refused, write

from dockctl.campaign.scenario import Scenario
from dockctl.campaign.vehicle import (
    SHIPPED,
    added_mass,
    damping,
    mass_matrix,
    rigid_body_mass,
    vehicle_model,
)
from dockctl.sim.core.vehicle import true_docking_theta, true_predock_theta
from dockctl.sim.mission import simulate
from dockctl.sim.pack import pack

HOME_I = vehicle_model()


def test_total_mass_matrix_is_symmetric_positive_definite():
    M = mass_matrix(HOME_I)
    np.testing.assert_array_equal(M, M.T)
    assert np.linalg.eigvalsh(M).min() > 0.5


def test_rigid_body_coupling_is_minus_m_skew_rg():
    M_RB = rigid_body_mass(HOME_I)
    # -m S(r_g) with m = 15 kg, r_g = (0, 0, 0.04): [[0, 0.6, 0], [-0.6, 0, 0], [0, 0, 0]]
    np.testing.assert_allclose(M_RB[:3, 3:], [[0, 0.6, 0], [-0.6, 0, 0], [0, 0, 0]])
    np.testing.assert_allclose(added_mass(HOME_I)[3:, 3:].diagonal(), [0.2, 0.5, 0.5])


def test_reduced_model_parameters_match_table_1():
    M, D = mass_matrix(HOME_I), damping(HOME_I)
    np.testing.assert_allclose(true_predock_theta(M, D), [21, 33, 8, 1.0, -12, 3])
    np.testing.assert_allclose(true_docking_theta(M, D), [21, 8, 0.9, 4, 1.5, 29, 33, 30])


@pytest.mark.parametrize("me, ae, de", [(0.1, 0.0, 0.0), (0.0, -0.2, 0.3)])
def test_dispersion_scales_the_right_matrices(me, ae, de):
    np.testing.assert_allclose(
        mass_matrix(HOME_I, me, ae),
        (1 + me) * rigid_body_mass(HOME_I) + (1 + ae) * added_mass(HOME_I),
    )
    assert damping(HOME_I, de)[0] == pytest.approx(8 * (1 + de))


def test_home_i_ships_with_the_paper_s_bounds_and_the_assumed_layout():
    c = pack([Scenario(propulsion={"model": "thrusters"})])[0]
    assert list(c["tau_max"]) == [60.0, 60.0, 10.0, 10.0] and c["n_thr"] == 4
    assert c["m_zg"] == 0.6 and c["thr_B"][5, 0] == pytest.approx(10 / 42, rel=1e-15)


def _vehicle(tmp_path, name: str, **changes) -> str:
    """A copy of HOME-I's file with the top-level keys changed in place (the other lines keep
    their numbers), written as tmp_path/name."""
    lines = (SHIPPED / "home_i.yaml").read_text().splitlines()
    for key, value in changes.items():
        at = next(i for i, line in enumerate(lines) if line.startswith(f"{key}:"))
        end = len(lines) if key == "thrusters" else at + 1  # the file's last block
        lines[at:end] = [f"{key}: {json.dumps(value)}"]
    (tmp_path / name).write_text("\n".join(lines) + "\n")
    return str(tmp_path / name)


def test_the_core_simulates_any_vehicle_file(tmp_path):
    """A copy of HOME-I flies the same mission bit for bit; one with half the surge bound is
    clipped there; one with its thrusters further out gives the allocation those arms."""
    copy = _vehicle(tmp_path, "copy.yaml")
    half = _vehicle(
        tmp_path, "half.yaml", bounds={"tau_u": 30, "tau_w": 60, "tau_p": 10, "tau_r": 10}
    )
    kw = {"current": {"speed": 0.3, "direction_deg": 150.0}, "time_limit_s": 60.0}
    home, same, weak = simulate(
        [
            Scenario(**kw),
            Scenario(**kw, vehicle={"file": copy}),
            Scenario(**kw, vehicle={"file": half}),
        ],
        record=True,
    )
    np.testing.assert_array_equal(home.trajectory["x"], same.trajectory["x"])
    assert home.saturation["tau_u"].peak_command > 30.0
    assert weak.trajectory["tau_u"].max() == pytest.approx(30.0)
    assert weak.saturation["tau_u"].fraction > home.saturation["tau_u"].fraction
    arms = [
        {"position_m": [0.0, side * 0.3, 0.0], "direction": d}
        for d in ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0])
        for side in (-1.0, 1.0)
    ]
    wide = _vehicle(tmp_path, "wide.yaml", thrusters=arms)
    c = pack([Scenario(propulsion={"model": "thrusters"}, vehicle={"file": wide})])[0]
    assert c["thr_B"][5, 0] == pytest.approx(0.3) and c["thr_B"][3, 2] == pytest.approx(-0.3)


def test_a_vehicle_file_is_found_beside_the_campaign_and_validated_like_one(tmp_path):
    """A relative path is the campaign file's, whatever the working folder; each problem of a
    vehicle file is a line located in it; a file that is not there, at the field naming it."""
    (tmp_path / "vehicles").mkdir()
    _vehicle(tmp_path / "vehicles", "mine.yaml", mass_kg=-3.0, bounds={"tau_u": 60})
    f = write(tmp_path, "name: v\nbase:\n  vehicle: {file: vehicles/mine.yaml}\n")
    mine = tmp_path / "vehicles" / "mine.yaml"
    r = dockctl("validate", f, cwd=tmp_path.parent)
    assert (r.returncode, r.stdout) == (2, "")
    assert r.stderr.splitlines() == [
        f"{mine}:10:10: mass_kg: Input should be greater than 0",
        f"{mine}:21:9: bounds: missing required key 'tau_w'",
        f"{mine}:21:9: bounds: missing required key 'tau_p'",
        f"{mine}:21:9: bounds: missing required key 'tau_r'",
    ]
    (tmp_path / "vehicles" / "list.yaml").write_text("- 15.0\n")
    lst = write(tmp_path, "name: v\nbase:\n  vehicle: {file: vehicles/list.yaml}\n", "l.yaml")
    assert (
        refused(lst)
        == f"{tmp_path / 'vehicles' / 'list.yaml'}:1:1: a vehicle file must be a mapping of keys"
    )
    g = write(tmp_path, "name: v\nbase:\n  vehicle: {file: home_j}\n", "g.yaml")
    assert (
        refused(g)
        == f"{g}:3:19: base.vehicle.file: no such vehicle file (shipped: bluerov2_heavy, home_i, rexrov2)"
    )
    _vehicle(tmp_path / "vehicles", "mine.yaml")
    sweep = (
        "name: v\nbase: {time_limit_s: 5}\nsweep: {vehicle.file: [home_i, vehicles/mine.yaml]}\n"
    )
    h = write(tmp_path, sweep, "h.yaml")
    r = dockctl(
        "run", h, "-o", tmp_path / "run", "--logs", "none", "--no-report", cwd=tmp_path.parent
    )
    assert r.returncode == 0
    resolved = yaml.safe_load((tmp_path / "run" / "campaign.yaml").read_text())
    assert resolved["sweep"]["vehicle.file"] == ["home_i", str(mine)]
    # the run is tied to the vehicle's numbers: an edited file is not the run's to resume
    _vehicle(tmp_path / "vehicles", "mine.yaml", damping=[9.0, 20.0, 30.0, 1.5, 2.8, 3.0])
    r = dockctl("run", h, "-o", tmp_path / "run", "--resume", "--logs", "none", "--no-report")
    assert r.returncode == 2 and "its content hash differs" in r.stderr


def test_dockctl_vehicle_prints_what_the_file_implies():
    """HOME-I's numbers from Table 1 by hand: M = M_RB + M_A has m_u 21, m_w 29, roll 0.9
    and pitch 1.05 kg m^2; z_g W = 0.04 x 15 x 9.81; two 30 N thrusters (21 N reverse) an
    axis, 0.238 m either side."""
    r = dockctl("vehicle", "home_i", "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    zgW = 0.04 * 15.0 * 9.81
    assert doc["u_crit_mps"] == pytest.approx(np.sqrt(zgW / (29.0 - 21.0)), rel=1e-12)
    assert doc["u_crit_mps"] == pytest.approx(0.86, abs=0.005)  # model.md's
    roll, pitch = doc["natural"]["roll"], doc["natural"]["pitch"]
    assert roll["period_s"] == pytest.approx(2 * np.pi * np.sqrt(0.9 / zgW), rel=1e-12)
    assert pitch["period_s"] == pytest.approx(2 * np.pi * np.sqrt(1.05 / zgW), rel=1e-12)
    assert roll["damping_ratio"] == pytest.approx(1.5 / (2 * np.sqrt(0.9 * zgW)), rel=1e-12)
    axes = doc["axes"]
    assert axes["surge"]["thrusters"] == pytest.approx([60.0, 42.0])
    assert axes["heave"]["thrusters"] == pytest.approx([60.0, 42.0])
    for moment in ("roll", "yaw"):  # the reverse thruster limits: 2 x 21 N x 0.238 m
        assert axes[moment]["thrusters"] == pytest.approx([10.0, 10.0])
    assert axes["surge"]["top_speed"]["ideal"] == pytest.approx(60.0 / 8.0)
    assert axes["surge"]["top_speed"]["thrusters"] == pytest.approx([60.0 / 8.0, 42.0 / 8.0])
    assert axes["yaw"]["top_speed"]["ideal"] == pytest.approx(10.0 / 3.0)
    assert "top_speed" not in axes["roll"]
    text = dockctl("vehicle", "home_i").stdout.splitlines()
    assert text[1] == "U_crit (R1, where the Munk moment outgrows the restoring one): 0.858 m/s"
    assert text[2] == "natural period: roll 2.46 s (damping ratio 0.33), pitch 2.65 s (0.56)"


@pytest.mark.parametrize(
    "edit, problem",
    [
        (
            ("[6.0, 0.1, 0.0, 0.0, 0.05, 0.0]", "[-30.0, 0.1, 0.0, 0.0, 0.05, 0.0]"),
            ":14:3: added_mass: M_A is not positive definite (its least eigenvalue is -30)",
        ),
        (
            ("inertia_kgm2: [0.7, 0.55, 0.5]", "inertia_kgm2: [0.01, 0.55, 0.5]"),
            ":12:15: inertia_kgm2: M_RB is not positive definite (its least eigenvalue is "
            "-0.01398)",
        ),
        (
            ("direction: [0.0, 0.0, 1.0]", "direction: [1.0, 0.0, 0.0]"),
            ":23:3: thrusters: the layout cannot produce heave or roll",
        ),
        (
            ("damping: [8.0,", "damping: [-8.0,"),
            ":20:11: damping[0]: must not be negative, not -8",
        ),
    ],
)
def test_a_broken_vehicle_file_is_one_located_line_and_exit_2(tmp_path, edit, problem):
    """An indefinite added mass, a roll inertia below m z_g^2 (the rigid body's mass matrix
    indefinite), a layout with no heave, a damping that feeds energy in: each named at its
    field, by dockctl vehicle and by a campaign that flies it."""
    broken = tmp_path / "broken.yaml"
    broken.write_text((SHIPPED / "home_i.yaml").read_text().replace(*edit))
    r = dockctl("vehicle", broken)
    assert (r.returncode, r.stdout, r.stderr) == (2, "", f"{broken}{problem}\n")
    f = write(tmp_path, "name: v\nbase:\n  vehicle: {file: broken.yaml}\n")
    assert refused(f) == f"{broken}{problem}"
