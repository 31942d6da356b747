"""model.md sec. 8: the figures a correct implementation reproduces."""

import numpy as np
import pytest
from conftest import WHOLE_MISSIONS, at


def test_step1_lateral_deviation_peak(predock_run):
    tr = predock_run.trajectory
    i = np.argmax(np.abs(tr["y"]))
    assert abs(tr["y"][i]) == pytest.approx(1.06, abs=0.05)
    assert tr["t"][i] == pytest.approx(10.8, abs=0.5)


def test_step1_convergence(predock_run):
    tr = predock_run.trajectory
    t = tr["t"]
    assert np.abs(tr["gamma"][t >= 20]).max() < 0.01
    assert at(tr, "eps", 50) == pytest.approx(0.08, abs=0.02)
    assert tr["u_r"].max() == pytest.approx(1.11, abs=0.05)
    assert np.abs(tr["r"][t >= 5]).max() <= 0.03
    assert np.abs(tr["tau_u_cmd"][t >= 2]).max() <= 12.0


def test_step1_heading_antiparallel_and_current_estimated(predock_run):
    tr = predock_run.trajectory
    assert tr["t"][-1] == pytest.approx(60.0)
    assert abs(tr["V_w_hat"][-1] - 0.4) < 0.005
    assert tr["psi_w_hat"][-1] == pytest.approx(5 * np.pi / 6, abs=0.005)
    assert tr["psi"][-1] - 5 * np.pi / 6 == pytest.approx(-np.pi, abs=0.01)
    assert predock_run.outcome == "positioned" and predock_run.success


def test_step2_ideal(docking_ideal):
    r, tr = docking_ideal, docking_ideal.trajectory
    assert r.outcome == "docked"
    assert np.abs(tr["e_v"][tr["t"] >= 3]).max() < 0.01
    assert r.time_to_dock_s == pytest.approx(17.9, abs=0.5)
    assert r.landing_offset_m < 0.01
    assert r.max_roll_rad == pytest.approx(0.25, abs=0.03)
    assert tr["w"].max() == pytest.approx(0.43, abs=0.03)
    assert np.abs(tr["u_r"]).max() == pytest.approx(0.19, abs=0.02)
    assert at(tr, "tau_p", 5) == pytest.approx(1.0, abs=0.4)


@pytest.mark.parametrize("run", ["clean", "noise_0.5", "noise_1.0"])
def test_step2_with_camera_and_dead_reckoning(docking_camera_runs, run):
    r = docking_camera_runs[run]
    tr = r.trajectory
    assert r.outcome == "docked"
    assert r.time_to_dock_s == pytest.approx(17.85, abs=0.5)
    assert r.landing_offset_m < 0.005
    unseen = (tr["target_seen"] == 0) & (tr["phase"] == 2)
    first = np.argmax(unseen)
    assert unseen[first:-1].all()  # unseen from then on, down to touchdown
    height = 20.0 - tr["z"][first]
    assert height == pytest.approx(0.09, abs=0.02)
    assert r.time_to_dock_s - tr["t"][first] == pytest.approx(2.6, abs=0.3)


def test_outer_grid_without_dead_reckoning_loses_the_target(docking_camera_runs):
    r = docking_camera_runs["outer_grid_no_dr"]
    tr = r.trajectory
    assert r.outcome == "target_lost" and not r.success
    assert r.end_time_s == pytest.approx(10.4, abs=0.3)
    assert 20.0 - tr["z"][-1] == pytest.approx(0.41, abs=0.03)


def test_whole_missions_all_dock(whole_missions):
    for s, r in zip(WHOLE_MISSIONS, whole_missions, strict=True):
        label = f"V_w={s.current.speed} psi_w={s.current.direction_deg}"
        assert r.outcome == "docked", label
        assert 37.0 <= r.switch_time_s <= 41.0, label
        assert 55.5 <= r.time_to_dock_s <= 64.0, label
        assert r.landing_offset_m < 0.02, label
