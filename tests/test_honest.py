"""What the vehicle cannot know, it does not get, and the judge judges as a platform would
(model.md secs. 3.1, 7): the navigation filter runs on the commands and its own tuning, step 1
sees the target through the camera's detection, the lost-target clock counts seconds, and a
landing may be judged by its horizontal speed too."""

from __future__ import annotations

import numpy as np
import pytest

from dockctl.campaign.paths import with_overrides
from dockctl.campaign.scenario import Scenario
from dockctl.sim.mission import simulate

AT_SEA = Scenario(
    steps="predock",
    predock_hold=True,
    time_limit_s=30.0,
    current={"speed": 0.2, "direction_deg": 150.0},
    navigation={"mode": "filtered"},
    propulsion={"model": "thrusters"},
)


def _at(T: dict[str, np.ndarray], name: str, t: float) -> float:
    return float(T[name][np.searchsorted(T["t"], t - 1e-9)])


def test_the_filter_is_driven_by_the_commands_not_by_the_thrust_a_fault_delivers():
    """A thruster that fails at 20 s changes the force at once; a filter driven by the
    delivered force would know it at once, before any sensor could tell. Driven by the
    commands (and the thrusters' nominal lag and deadband), its estimate of u_r is the same
    as without the fault until the sensors see the difference."""
    fault = {"active": "thruster", "thruster": {"start_s": 20.0, "thruster": 1, "efficiency": 0.0}}
    healthy, failed = simulate(
        [AT_SEA, with_overrides(AT_SEA, {"faults": fault})], seeds=[3, 3], record=True
    )
    a, b = healthy.trajectory, failed.trajectory
    assert _at(a, "nav_u_r", 19.9) == _at(b, "nav_u_r", 19.9)
    # the thrust is gone at once, and the plant slows: the truth differs within 0.1 s
    assert abs(_at(a, "tau_u", 20.05) - _at(b, "tau_u", 20.05)) > 1.0
    # the filter, before the next DVL sample (20.2 s), has only the gyros' few mrad/s
    assert abs(_at(a, "nav_u_r", 20.15) - _at(b, "nav_u_r", 20.15)) < 2e-4


def test_the_filter_s_tuning_is_its_own_not_the_sensors_true_noise():
    """The filter starts from the first fix with its own figure of the USBL's noise: a USBL
    four times noisier changes the fixes, not the variance the filter believes in."""
    noisy = with_overrides(AT_SEA, {"navigation.usbl.sigma_m": 0.2})
    tuned = with_overrides(AT_SEA, {"navigation.filter.usbl_sigma_m": 0.2})
    nominal, worse, own = (r.trajectory for r in simulate([AT_SEA, noisy, tuned], record=True))
    assert nominal["nav_sd_x"][0] == pytest.approx(0.05, rel=0.01)
    assert worse["nav_sd_x"][0] == pytest.approx(nominal["nav_sd_x"][0], rel=1e-6)
    assert own["nav_sd_x"][0] == pytest.approx(0.2, rel=0.01)


WHOLE = Scenario(time_limit_s=100.0, current={"speed": 0.2, "direction_deg": 150.0})


def test_step_1_does_not_see_the_target_through_a_camera_blackout():
    """The geometry alone would see the pattern and switch at about 35 s; blacked out until
    60 s the camera sees nothing, so the switch waits for the camera to see again."""
    [free] = simulate([WHOLE])
    [blind] = simulate([with_overrides(WHOLE, {"camera.outages_s": [[0.0, 60.0]]})])
    assert free.switch_time_s < 45.0
    assert 60.0 + 3.0 - 0.02 <= blind.switch_time_s < 64.0  # then settle_s of seeing


def test_step_1_does_not_switch_in_water_where_the_pattern_is_not_detected():
    """From the DP plane, 3 m up, in water of 2 /m the pattern's contrast is below the
    detector's threshold: the vehicle holds and never switches (step 2 could not see it)."""
    murky = with_overrides(WHOLE, {"water.attenuation_per_m": 2.0, "time_limit_s": 60.0})
    [r] = simulate([murky])
    assert (r.outcome, r.attempts) == ("timeout", 0)


def test_the_lost_target_clock_counts_seconds_at_any_frame_rate():
    """Step 2 alone, the camera blacked out from 1 s: lost_timeout_s 2 s is 2 s whether the
    camera takes a frame every step or 15 a second (it was about 13 s at 15 Hz, a step
    counted a frame, and the camera saw again at 6 s)."""
    base = Scenario(
        steps="docking",
        start={"x": 0.3, "y": 0.2, "heading_deg": 0.0},
        camera={"outages_s": [[1.0, 6.0]]},
    )
    ends = []
    for rate in (None, 15.0):
        [r] = simulate([with_overrides(base, {"camera.frame_rate_hz": rate})])
        assert r.outcome == "target_lost"
        ends.append(r.end_time_s)
    assert ends[0] == pytest.approx(3.0, abs=0.02)
    assert ends[1] == pytest.approx(3.0, abs=0.1)  # within a frame


def test_a_landing_that_slides_is_judged_by_the_horizontal_limit():
    """The same landing docks with no horizontal limit and is a hard landing under one it
    passes; the speed margin is the nearer of the two limits'."""
    base = Scenario(steps="docking", start={"x": 0.5, "y": 0.5, "heading_deg": 0.0})
    strict = with_overrides(base, {"success.max_horizontal_speed_mps": 1e-4})
    loose = with_overrides(base, {"success.max_horizontal_speed_mps": 5.0})
    free, slid, wide = simulate([base, strict, loose])
    assert free.outcome == wide.outcome == "docked"
    assert slid.outcome == "hard_landing"
    assert slid.margins["speed"] < 0 <= free.margins["speed"]
    assert wide.margins["speed"] == free.margins["speed"]
