"""Docking at sea: the sensors of the filtered navigation, the navigation filter, the robust
variant against the numbers the issue asks of it, and the campaign features they use."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from commands import cases, dockctl, refused, write

from dockctl.campaign import Cases, from_source
from dockctl.campaign.scenario import Scenario
from dockctl.campaign.yamlsrc import parse
from dockctl.report.summary import check_expectations
from dockctl.sim.mission import simulate
from dockctl.sim.navigation import Noise
from dockctl.sim.pack import pack

FILTERED = {"navigation": {"mode": "filtered"}}
SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def test_sensors_sample_at_their_own_rates():
    c = pack([Scenario(**FILTERED)])[0]  # dt = 0.01 s
    assert (c["usbl_every"], c["usbl_delay"], c["dvl_every"]) == (100, 20, 20)
    assert (c["depth_every"], c["ahrs_every"], c["gyro_every"]) == (10, 2, 1)
    np.testing.assert_allclose(c["ahrs_sigma"], [0.003, 0.003, 0.01])
    assert (c["nav_m"] == [21.0, 33.0, 29.0]).all()  # the filter knows the nominal vehicle


def test_the_heading_bias_is_drawn_once_per_case_from_its_seed():
    c = pack([Scenario(**FILTERED)])[0]
    biases = [Noise(c, seed).heading_bias() for seed in range(400)]
    assert Noise(c, 7).heading_bias() == biases[7]
    assert np.std(biases) == pytest.approx(0.02, rel=0.1)
    white = pack([Scenario()])[0]
    assert Noise(white, 7).heading_bias() == 0.0


def test_the_filter_estimates_position_and_current_from_its_sensors():
    """Step 1 alone against 0.4 m/s: the observer fed by the filter finds the current, and
    the position it is given stays within a few USBL sigmas of the truth."""
    s = Scenario(
        steps="predock",
        predock_hold=True,
        time_limit_s=90.0,
        current={"speed": 0.4, "direction_deg": 150.0},
        **FILTERED,
    )
    [r] = simulate([s], seeds=[3], record=True)
    tr = r.trajectory
    late = tr["t"] > 60
    V = np.hypot(tr["v_wx_hat"][late], tr["v_wy_hat"][late])
    assert np.abs(V - 0.4).max() < 0.03
    direction = np.arctan2(tr["v_wy_hat"][late], tr["v_wx_hat"][late])
    assert np.abs(direction - np.radians(150)).max() < 0.1  # the heading bias, and noise
    err = np.hypot(tr["x_hat"] - tr["x"], tr["y_hat"] - tr["y"])[late]
    assert np.sqrt(np.mean(err**2)) < 0.1


def test_noise_free_sensors_give_the_ideal_mission():
    quiet = {
        "mode": "filtered",
        "usbl": {"sigma_m": 0.0, "latency_s": 0.0},
        "dvl": {"sigma_mps": 0.0},
        "depth": {"sigma_m": 0.0},
        "ahrs": {"sigma_roll_pitch_rad": 0.0, "sigma_heading_rad": 0.0, "heading_bias_rad": 0.0},
        "gyro": {"sigma_radps": 0.0},
    }
    base = {"current": {"speed": 0.2, "direction_deg": 150.0}, "time_limit_s": 150.0}
    ideal, filtered = simulate([Scenario(**base), Scenario(**base, navigation=quiet)])
    assert ideal.outcome == filtered.outcome == "docked"
    assert filtered.time_to_dock_s == pytest.approx(ideal.time_to_dock_s, abs=1.0)
    assert filtered.landing_offset_m < 0.02


def test_under_the_paper_variant_the_scenario_fields_of_robust_change_nothing():
    base = Scenario(current={"speed": 0.2, "direction_deg": 30.0}, time_limit_s=100.0)
    tuned = Scenario(
        current={"speed": 0.2, "direction_deg": 30.0},
        time_limit_s=100.0,
        control={
            "variant": "paper",
            "surge_limit": 0.3,
            "k_x": 1.0,
            "max_roll_rad": 0.1,
            "k_roll_lateral": 6.0,
            "touchdown_speed_mps": 0.2,
        },
    )
    a, b = simulate([base, tuned])
    assert (a.end_time_s, a.landing_offset_m, a.max_roll_rad) == (
        b.end_time_s,
        b.landing_offset_m,
        b.max_roll_rad,
    )


def test_step_2_steers_the_lateral_offset_by_a_bounded_roll():
    """R8 (docs/robust.md): across a weak current law (31) rolls past its bound to keep the
    target on the optical axis and lands 15-19 cm off; the roll angle that steers the offset
    stays near max_roll_rad, and with the quicker touchdown lands at least twice as close."""
    for y0 in (0.15, -0.15):
        kw = {
            "steps": "docking",
            "start": {"x": 0.0, "y": y0, "heading_deg": 0.0},
            "current": {"speed": 0.02, "direction_deg": 90.0},
        }
        law_31 = {"variant": "robust", "max_roll_rad": 0.12, "k_roll": 1.0}
        r8 = {**law_31, "k_roll_lateral": 6.0, "touchdown_speed_mps": 0.1}
        a, b = simulate([Scenario(**kw, control=law_31), Scenario(**kw, control=r8)], record=True)
        roll = [np.abs(r.trajectory["phi"][r.trajectory["phase"] == 2]).max() for r in (a, b)]
        assert a.outcome == b.outcome == "docked"
        assert roll[1] < 0.14 < 0.2 < roll[0]
        assert a.landing_offset_m > 0.1 and b.landing_offset_m < a.landing_offset_m / 2
        assert abs(b.touchdown_speed_mps - 0.1) < 0.01 and a.touchdown_speed_mps < 0.05


def test_the_robust_switch_cannot_stall():
    """R6: with a still-vehicle gate that never holds, the switch waits switch_wait_s with the
    thresholds doubled, then falls back on sec. 7's condition alone after twice that; with no
    wait the case times out hovering."""
    kw = {"current": {"speed": 0.2, "direction_deg": 150.0}, "time_limit_s": 200.0}
    never = {"variant": "robust", "switch_max_yaw_rate_rad_s": 1e-9}
    free, stalled, waited = simulate(
        [
            Scenario(**kw, control={"variant": "robust"}),
            Scenario(**kw, control=never),
            Scenario(**kw, control={**never, "switch_wait_s": 15.0}),
        ]
    )
    assert stalled.outcome == "timeout" and stalled.switch_time_s is None
    assert waited.outcome == free.outcome == "docked"
    # sec. 7's condition first held about t_settle (3 s) before the free case's switch
    assert waited.switch_time_s > free.switch_time_s + 2 * 15.0 - 3.0


def test_the_laws_may_read_the_current_from_the_navigation_filter(tmp_path):
    """R9: with current_estimate: filter the current the laws are given (recorded as V_w_hat,
    psi_w_hat) is the filter's X[6:8], not observer (19)'s; outside the filtered mode there is
    no filter to read, a located error."""
    kw = {"navigation": {"mode": "filtered"}, "time_limit_s": 30.0}
    kw["current"] = {"speed": 0.3, "direction_deg": 60.0}
    robust = {"variant": "robust", "current_estimate": "filter"}
    [r] = simulate([Scenario(**kw, control=robust)], record=True)
    T = r.trajectory
    np.testing.assert_allclose(T["V_w_hat"], np.hypot(T["nav_v_cx"], T["nav_v_cy"]), atol=1e-12)
    assert np.abs(T["V_w_hat"] - np.hypot(T["v_wx_hat"], T["v_wy_hat"])).max() > 1e-3
    f = write(
        tmp_path, "name: bad\nbase:\n  control: {variant: robust, current_estimate: filter}\n"
    )
    assert refused(f) == (
        f"{f}:3:48: base.control.current_estimate: filter reads the navigation filter's "
        "current, which runs only with navigation.mode: filtered (not white)"
    )


def _run(tmp_path, name: str, text: str | None = None, *args):
    f = write(tmp_path, text, f"{name}.yaml") if text else SCENARIOS / f"{name}.yaml"
    out = tmp_path / name
    r = dockctl("run", f, "-o", out, "--logs", "none", "--no-report", *args)
    return r, json.loads((out / "summary.json").read_text())


def _robust(name: str) -> str:
    text = (SCENARIOS / f"{name}.yaml").read_text()
    return text.replace("\nbase:\n", "\nbase:\n  control: {variant: robust}\n", 1)


def test_robust_docks_the_main_job_within_2_cm(tmp_path):
    _run(tmp_path, "current_sweep", _robust("current_sweep"))
    rows = cases(tmp_path / "current_sweep")
    assert len(rows) == 18 and all(c["outcome"] == "docked" for c in rows)
    assert max(c["landing_offset_m"] for c in rows) <= 0.02


# The whole 1000-case campaigns are measured by `make tables` (the README's table); the suite
# flies their first FIRST cases, the same draws, and holds them to the campaigns' bars.
FIRST = ",".join(f"c{i:04d}" for i in range(200))


@pytest.mark.slow
def test_robust_docks_99_percent_of_monte_carlo(tmp_path):
    _, summary = _run(tmp_path, "monte_carlo", _robust("monte_carlo"), "--only", FIRST)
    assert summary["aggregate"]["cases"] == 200
    assert summary["aggregate"]["success_rate"] >= 0.99
    assert set(summary["aggregate"]["outcomes"]) <= {"docked", "timeout", "tilted_landing"}


@pytest.mark.slow
def test_at_sea_meets_its_expectations_under_robust(tmp_path):
    """Judged at 0.2 rad and 200 s with up to 0.7 m/s of current; 200 cases reach every bar
    of the campaign's (their interval's lower bound just: 98.1%)."""
    r, summary = _run(tmp_path, "at_sea", None, "--only", FIRST)
    agg = summary["aggregate"]
    assert agg["cases"] == 200 and agg["success_rate"] >= 0.99
    assert set(agg["outcomes"]) <= {"docked", "timeout"}  # no tilt past 0.2 rad, no tumble
    assert agg["landing_offset_m"]["p99"] <= 0.05 and agg["time_to_dock_s"]["p90"] <= 120
    assert agg["saturated_fraction_worst"]["p95"] <= 0.05
    assert {e["name"] for e in summary["expectations"]} == {
        "success_rate",
        "success_rate_ci95_low",
        "p90_time_to_dock_s",
        "p99_landing_offset_m",
        "tumbled_cases",
        "diverged_cases",
        "p95_worst_saturated_fraction",
    }
    assert all(e["ok"] for e in summary["expectations"]) and r.returncode == 0


def test_common_random_numbers_give_every_grid_point_the_same_draws_and_seeds():
    text = """\
name: crn
seed: 4
common_random_numbers: true
sweep:
  control.variant: [paper, robust]
monte_carlo:
  cases: 3
  params:
    start.y: {dist: uniform, low: -1, high: 1}
"""
    cases = list(Cases(from_source(parse(text), text).campaign))
    assert [c.seed for c in cases[:3]] == [c.seed for c in cases[3:]]
    assert [c.overrides["start.y"] for c in cases[:3]] == [
        c.overrides["start.y"] for c in cases[3:]
    ]
    plain = text.replace("common_random_numbers: true\n", "")
    seeds = [c.seed for c in Cases(from_source(parse(plain), plain).campaign)]
    assert len(set(seeds)) == 6


def test_the_new_expectations_say_by_how_much():
    from dockctl.campaign import Expect

    agg = {
        "cases": 12,
        "success_rate_ci95": [0.97, 1.0],
        "landing_offset_m": {"p99": 0.12},
        "saturated_fraction_worst": {"p95": 0.01},
        "outcomes": {"docked": 10, "tumbled": 2},
    }
    e = Expect(
        min_success_rate_ci95_low=0.98,
        max_p99_landing_offset_m=0.1,
        max_saturated_fraction_p95=0.05,
        max_outcome_count={"tumbled": 0, "diverged": 0},
    )
    reasons = [x["reason"] for x in check_expectations(e, agg)]
    assert reasons == [
        "success_rate_ci95_low = 0.97 should be at least 0.98 (off by 0.01)",
        "p99_landing_offset_m = 0.12 m should be at most 0.1 m (off by 0.02 m)",
        "p95_worst_saturated_fraction = 0.01, at most 0.05",
        "tumbled_cases = 2 should be at most 0 (off by 2)",
        "diverged_cases = 0, at most 0",
    ]


def test_a_latency_longer_than_the_filter_keeps_is_a_located_error(tmp_path):
    f = write(
        tmp_path,
        """\
name: bad
base:
  dt: 0.001
  navigation: {mode: filtered, usbl: {latency_s: 0.3}}
""",
    )
    assert refused(f) == (
        f"{f}:4:50: base.navigation.usbl.latency_s: 0.3 s is 300 steps of dt; the navigation "
        "filter keeps 63 (shorten the latency or lengthen dt)"
    )


def test_the_filter_estimates_the_heading_bias_and_says_how_well():
    """The AHRS heading bias is a state of the navigation filter (which starts from a first
    fix, not the truth): at the switch of at_sea.yaml's first 20 cases its estimate is within
    0.01 rad of the truth in 19 (95.3% of the campaign's 1000, none off by 0.025), and the
    standard deviation the filter reports is of the size of its error."""
    from dockctl.campaign import load
    from dockctl.campaign.paths import with_overrides

    cases = Cases(load(SCENARIOS / "at_sea.yaml").campaign)
    errors, sds = [], []
    for i in range(20):
        c = cases[i]
        s = with_overrides(cases.scenario(c), {"record_rate_hz": 2.0})
        [r] = simulate([s], [c.seed], record=True)
        T = r.trajectory
        k = int(np.argmax(T["phase"] == 2))
        assert k > 0 and np.all(T["heading_bias"] == T["heading_bias"][0])  # one draw a case
        errors.append(T["nav_heading_bias"][k] - T["heading_bias"][k])
        sds.append(T["nav_sd_heading_bias"][k])
        assert np.all(T["nav_sd_heading_bias"][1:] < T["nav_sd_heading_bias"][0])  # it learns
    assert sum(abs(e) < 0.01 for e in errors) >= 19 and max(map(abs, errors)) < 0.025
    assert 0.3 < np.std(errors) / np.median(sds) < 3.0


def test_outside_the_filtered_mode_navigation_is_the_measured_state_without_uncertainty():
    [r] = simulate([Scenario(steps="docking", time_limit_s=2.0)], record=True)
    T = r.trajectory
    for n in ("x", "y", "psi", "u_r"):  # ideal navigation: measured before the step it drives
        np.testing.assert_array_equal(T[f"nav_{n}"][:-1], T[n][:-1])
    for n in ("nav_sd_x", "nav_sd_heading_bias", "nav_heading_bias", "heading_bias"):
        assert not T[n].any()
