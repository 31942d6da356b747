"""Docking in a sea that moves (docs/robust.md R10): the filter's current that may move, step 2's
heading that follows a turning current, the surge bound that holds in step 2 and gives way
to a pitch that runs away, and moving_sea.yaml against the bars of its campaign."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from commands import dockctl

from dockctl.campaign.scenario import Scenario
from dockctl.sim.core.robust import pitch_recovery
from dockctl.sim.mission import simulate
from dockctl.sim.pack import pack

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
AT_SEA_STEP_2 = {  # the robust variant's step-2 parameters of at_sea.yaml
    "variant": "robust",
    "max_roll_rad": 0.12,
    "k_roll": 1.0,
    "level_height_m": 0.1,
    "k_lat_docking": 0.5,
    "k_roll_lateral": 6.0,
    "touchdown_speed_mps": 0.1,
}


def test_sigma_fraction_scales_the_speed_s_deviation_with_the_mean():
    """sigma_fraction f at mean V is sigma_mps = f V: the same process, bit for bit."""
    kw = {"time_limit_s": 20.0}
    as_fraction = {"speed": 0.4, "variation": {"tau_s": 15.0, "sigma_fraction": 0.25}}
    as_speed = {"speed": 0.4, "variation": {"tau_s": 15.0, "sigma_mps": 0.1}}
    a, b = simulate(
        [Scenario(**kw, current=as_fraction), Scenario(**kw, current=as_speed)], [3, 3], True
    )
    assert pack([Scenario(current=as_fraction)])[0]["cur_sigma"][0] == 0.25 * 0.4
    np.testing.assert_array_equal(a.trajectory["v_cx"], b.trajectory["v_cx"])
    assert np.std(a.trajectory["v_cx"]) > 0.01


def _filtered_direction_after_a_gust(walk: float) -> dict[float, float]:
    """The direction of the filter's current [deg] at times [s] around a 30-degree gust at
    40 s, hovering above the target."""
    s = Scenario(
        steps="predock",
        predock_hold=True,
        time_limit_s=80.0,
        navigation={"mode": "filtered", "current_walk": walk},
        current={"speed": 0.3, "step": {"time_s": 40.0, "direction_change_deg": 30.0}},
        control={"variant": "robust", "current_estimate": "filter"},
    )
    [r] = simulate([s], record=True)
    T = r.trajectory
    psi = np.degrees(np.arctan2(T["nav_v_cy"], T["nav_v_cx"]))
    return {t: float(psi[np.searchsorted(T["t"], t)]) for t in (39.0, 45.0, 60.0)}


def test_the_filter_s_current_walk_says_how_fast_its_estimate_follows_the_sea():
    """navigation.current_walk: at 1e-5 (nearly constant) the estimate has taken a little over
    half of a gust 20 s later; at 1e-3 nearly all of it within 5 s."""
    slow, quick = _filtered_direction_after_a_gust(1e-5), _filtered_direction_after_a_gust(1e-3)
    assert abs(slow[39.0]) < 2 and abs(quick[39.0]) < 2
    assert slow[45.0] < 10 and 12 < slow[60.0] < 22
    assert quick[45.0] > 25 and abs(quick[60.0] - 30) < 2


def test_step_2_s_heading_follows_a_current_that_turns():
    """R10: the current turns 25 degrees 2 s into the descent. Held into the current of the
    switch, the vehicle drifts across at V sin(25 deg) and misses the platform; with
    track_current its heading follows and it docks within 5 cm."""
    kw = {
        "steps": "docking",
        "start": {"x": 0.0, "y": 0.0, "heading_deg": 180.0},
        "current": {"speed": 0.3, "step": {"time_s": 2.0, "direction_change_deg": 25.0}},
    }
    held, tracked = simulate(
        [
            Scenario(**kw, control=AT_SEA_STEP_2),
            Scenario(**kw, control={**AT_SEA_STEP_2, "track_current": True}),
        ],
        record=True,
    )
    assert held.outcome == "missed_platform" and held.landing_offset_m > 0.25
    assert tracked.outcome == "docked" and tracked.landing_offset_m < 0.05
    turned = [np.degrees(r.trajectory["psi"][-1]) - 180.0 for r in (held, tracked)]
    assert abs(turned[0]) < 20 and turned[1] > 20


def test_the_surge_bound_gives_way_as_pitch_runs_away():
    """R1: the bound's share is whole up to 0.2 rad of pitch, half from 0.4 rad, either sign."""
    assert [pitch_recovery(t) for t in (0.0, 0.2, -0.2)] == [1.0, 1.0, 1.0]
    assert pitch_recovery(0.3) == pytest.approx(0.75) and pitch_recovery(-0.3) == 0.75
    assert pitch_recovery(0.4) == pitch_recovery(1.5) == 0.5


def test_step_2_s_surge_stays_below_the_munk_speed():
    """R1 in step 2: into a current beyond what it can hold the vehicle is swept off rather
    than surging past U_crit (0.86 m/s) and pitching over."""
    kw = {"steps": "docking", "start": {"x": 0.0, "y": 0.0, "heading_deg": 180.0}}
    kw["current"] = {"speed": 0.95}
    robust = {**AT_SEA_STEP_2, "surge_limit": 0.85, "surge_limit_quiet": 0.97}
    [r] = simulate([Scenario(**kw, control=robust)], record=True)
    assert r.outcome != "tumbled" and r.trajectory["alpha_u2"].max() <= 0.97 * 0.8577 + 1e-3


# the whole campaign is measured by `make tables` (the README's table); the suite flies its
# first 200 cases, the same draws, and holds them to the campaign's bars
FIRST = ",".join(f"c{i:04d}" for i in range(200))


@pytest.mark.slow
def test_moving_sea_meets_its_expectations_under_robust(tmp_path):
    out = tmp_path / "moving_sea"
    args = ("--only", FIRST, "--logs", "none", "--no-report", "-q")
    r = dockctl("run", SCENARIOS / "moving_sea.yaml", "-o", out, *args)
    summary = json.loads((out / "summary.json").read_text())
    agg = summary["aggregate"]
    assert agg["cases"] == 200 and agg["success_rate"] >= 0.98
    no_tumble = {"docked", "timeout", "missed_platform", "hard_landing"}
    assert set(agg["outcomes"]) <= no_tumble
    assert agg["landing_offset_m"]["p99"] <= 0.1 and agg["time_to_dock_s"]["p90"] <= 130
    assert [a for a in agg["saturation"] if a.startswith("thruster_")] == [
        "thruster_1",
        "thruster_2",
        "thruster_3",
        "thruster_4",
    ]
    # the interval's lower bound is the 1000 cases' bar: 200 reach it only with no failure
    failed = [e["name"] for e in summary["expectations"] if not e["ok"]]
    assert set(failed) <= {"success_rate_ci95_low"} and r.returncode == (1 if failed else 0)


def test_a_descent_into_a_strong_current_is_no_faster_than_the_pitch_holds():
    """R13: from the DP plane into a 0.75 m/s head current law (31) descends at about
    k_ew h + w_0 = 0.6 m/s, and the Munk moment (m_w - m_u) u w pitches the vehicle to 0.55
    rad; with descent_pitch_rad 0.15 the heave demand keeps alpha_w u within U_crit^2
    sin(0.15) and the pitch peaks a third lower (the demand binds once u has built up)."""
    kw = {"steps": "docking", "start": {"x": 0.0, "y": 0.0, "heading_deg": 180.0}}
    kw["current"] = {"speed": 0.75}
    robust = {**AT_SEA_STEP_2, "surge_limit": 0.85, "surge_limit_quiet": 0.97}
    free, bounded = simulate(
        [
            Scenario(**kw, control=robust),
            Scenario(**kw, control={**robust, "descent_pitch_rad": 0.15}),
        ],
        record=True,
    )
    u_crit2 = 0.8577**2  # HOME-I's U_crit (R1)
    assert np.abs(free.trajectory["theta"]).max() > 0.5
    T = bounded.trajectory
    assert bounded.outcome == "docked" and np.abs(T["theta"]).max() < 0.33
    k = T["phase"] == 2
    assert (T["alpha_w"][k] * np.abs(T["u_r"][k])).max() <= u_crit2 * math.sin(0.15) * 1.2
