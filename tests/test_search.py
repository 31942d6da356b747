"""Sec. 7's search descent: where the camera does not detect the pattern from the DP plane,
step 1 holds lower, a step at a time, until it does or its floor is reached."""

import math

import numpy as np

from dockctl.campaign.scenario import Scenario
from dockctl.sim.mission import simulate

# water of 1.1 /m and a faded pattern (contrast 0.5): exp(-1.1 r) / 2 is below the 0.02
# threshold beyond r = 2.9 m, so nothing is detected from the 3 m DP plane, all of it from 2 m
MURKY = {
    "time_limit_s": 200.0,
    "record_rate_hz": 10.0,
    "current": {"speed": 0.2, "direction_deg": 150.0},
    "water": {"attenuation_per_m": 1.1},
    "camera": {"frame_rate_hz": 15.0, "detection": {"contrast": 0.5}},
}


def _murky(**control) -> Scenario:
    return Scenario(**MURKY, control={"variant": "robust", **control})


def test_a_pattern_hidden_from_the_dp_plane_is_found_lower_and_the_vehicle_docks():
    assert 0.5 * math.exp(-1.1 * 3.0) < 0.02 < 0.5 * math.exp(-1.1 * 2.2)
    held, searched = simulate([_murky(), _murky(search_after_s=10.0)], [3, 3], record=True)
    z_dp = 20.0 - 3.0
    # without the search the vehicle holds on the DP plane for the whole mission
    assert held.outcome == "timeout" and held.attempts == 0
    T = held.trajectory
    assert np.abs(T["z"][T["t"] > 60.0] - z_dp).max() < 0.1
    # with it, it goes down in 0.5 m steps, sees the pattern and lands
    assert searched.outcome == "docked" and searched.attempts == 1
    T = searched.trajectory
    k = int(np.argmax(T["phase"] == 2))  # the switch
    height = 20.0 - T["z"][k]
    assert 1.0 - 0.1 < height < 3.0 - 0.5 + 0.1, height
    assert searched.landing_offset_m < 0.05


def test_the_search_goes_no_lower_than_its_floor():
    blind = _murky(search_after_s=5.0, search_step_m=0.4, search_floor_m=1.5)
    blind = blind.model_copy(update={"camera": blind.camera.model_copy(
        update={"detection": blind.camera.detection.model_copy(update={"contrast": 0.01})}
    )})  # fmt: skip
    [r] = simulate([blind], [3], record=True)
    assert r.outcome == "timeout" and r.attempts == 0
    T = r.trajectory
    lowest = T["z"][T["t"] > 150.0]
    assert np.abs(lowest - (20.0 - 1.5)).max() < 0.05  # held at the floor, not below
