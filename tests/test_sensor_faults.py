"""Sensors that fail (model.md sec. 3.1): dropouts and outliers at their configured rates, the
navigation filter's chi-square gate, and coasting through an outage with an uncertainty that
grows and bounds the error."""

from __future__ import annotations

import numpy as np
import pytest
from commands import refused, write
from scipy.stats import binomtest

from dockctl.campaign.scenario import Scenario
from dockctl.sim.mission import simulate

GATE = 0.999
OUTLIER = {"probability": 0.05, "magnitude": 5.0}


def _hover(duration: float = 600.0, gate: float | None = GATE, seed: int = 0, **sensors):
    """The trajectory of a vehicle holding above the target in the filtered mode."""
    nav = {"mode": "filtered", "gate_probability": gate, **sensors}
    s = Scenario(
        steps="predock",
        predock_hold=True,
        time_limit_s=duration,
        navigation=nav,
        current={"speed": 0.2},
        control={"variant": "robust"},
    )
    [r] = simulate([s], [seed], record=True)
    assert r.outcome == "positioned" and r.end_time_s > duration - 1
    return r.trajectory


def _arrivals(T: dict, sensor: str) -> np.ndarray:
    """The record rows at which a new sample of the sensor arrived."""
    t = T[f"{sensor}_t"]
    return np.flatnonzero(np.r_[t[0] >= 0, (np.diff(t) != 0) & (t[1:] >= 0)])


def _within_binomial(k: int, n: int, p: float) -> bool:
    return binomtest(k, n, p).pvalue > 0.01


def test_dropouts_and_outliers_happen_at_their_configured_rates():
    """Over 1500 s: 20% of the 1500 USBL fixes lost, 5% of those delivered gross (all of them
    rejected by the gate, no good one), 10% of the DVL's 7500 samples and 30% of the depth
    sensor's 15,000 lost."""
    T = _hover(
        1500.0,
        usbl={"dropout": {"probability": 0.2}, "outliers": OUTLIER},
        dvl={"dropout": {"probability": 0.1}},
        depth={"dropout": {"probability": 0.3}},
    )
    usbl, dvl, depth = (_arrivals(T, s) for s in ("usbl", "dvl", "depth"))
    assert _within_binomial(1500 - len(usbl), 1500, 0.2)
    rejected = int((T["usbl_accepted"][usbl] == 0).sum())
    assert _within_binomial(rejected, len(usbl), 0.05) and rejected > 0
    # the DVL and depth samples are faster than the 50 Hz record: count what the filter
    # received through the channels' arrival times (every sample is a new time)
    assert _within_binomial(7500 - len(dvl), 7500, 0.1)
    assert _within_binomial(15000 - len(depth), 15000, 0.3)


def test_the_gate_keeps_a_5_m_usbl_outlier_out_of_the_estimate():
    """With 5 m outliers in 5% of the fixes the ungated filter's position is metres off; the
    gated one's stays within 0.1 m of the truth, no further than with clean fixes, and no
    rejected fix moves the estimate by more than 0.1 m."""
    clean = _hover()
    ungated = _hover(gate=None, usbl={"outliers": OUTLIER})
    gated = _hover(usbl={"outliers": OUTLIER})

    def error(T):
        late = T["t"] > 20.0  # after the filter has converged from its first fix
        return np.hypot(T["nav_x"] - T["x"], T["nav_y"] - T["y"])[late].max()

    assert error(ungated) > 1.0
    assert error(gated) < 0.1 and error(gated) < error(clean) + 0.01
    rows = _arrivals(gated, "usbl")
    rejected = rows[gated["usbl_accepted"][rows] == 0]
    assert len(rejected) > 10
    jump = np.hypot(
        gated["nav_x"][rejected] - gated["nav_x"][rejected - 1],
        gated["nav_y"][rejected] - gated["nav_y"][rejected - 1],
    )
    assert jump.max() < 0.1


def test_through_a_usbl_outage_the_filter_coasts_and_its_uncertainty_bounds_its_error():
    """No fix from 100 to 120 s: the position's standard deviation grows (more than doubles),
    falls back once fixes return, and the error stays within three of it all along."""
    T = _hover(200.0, usbl={"dropout": {"windows_s": [[100.0, 120.0]]}})
    t = T["t"]
    assert not ((t >= 100.0) & (t < 120.0) & (np.diff(T["usbl_t"], prepend=-1.0) != 0)).any()
    sd = np.hypot(T["nav_sd_x"], T["nav_sd_y"])
    error = np.hypot(T["nav_x"] - T["x"], T["nav_y"] - T["y"])
    at = lambda time: sd[np.searchsorted(t, time)]  # noqa: E731
    assert at(119.9) > 2.0 * at(99.9) and at(140.0) < 0.6 * at(119.9)
    outage = (t > 100.0) & (t < 125.0)
    assert (error[outage] < 3.0 * sd[outage]).all()


def test_failures_stated_off_are_today_s_filter_bit_for_bit():
    """Zero probabilities and no window stated give the default sensors' mission bit for bit
    (the FAILS stream is not even drawn)."""
    base = _hover(120.0, gate=None)
    off = {"dropout": {"probability": 0.0, "windows_s": []}, "outliers": {"probability": 0.0}}
    stated = _hover(120.0, gate=None, usbl=off, dvl=off, depth=off)
    np.testing.assert_array_equal(base["nav_x"], stated["nav_x"])
    np.testing.assert_array_equal(base["nav_v_cx"], stated["nav_v_cx"])


@pytest.mark.parametrize(
    "navigation, problem",
    [
        (
            "{usbl: {dropout: {windows_s: [[30, 10]]}}}",
            "3:44: base.navigation.usbl.dropout.windows_s: Value error, window 0: [30.0, 10.0] "
            "is not 0 <= start < end",
        ),
        (
            "{gate_probability: 1.0}",
            "3:34: base.navigation.gate_probability: Input should be less than 1",
        ),
    ],
)
def test_bad_failure_settings_are_located_errors(tmp_path, navigation, problem):
    f = write(tmp_path, f"name: bad\nbase:\n  navigation: {navigation}\n")
    assert refused(f) == f"{f}:{problem}"
