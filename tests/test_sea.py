"""The current at the vehicle (model.md sec. 2.1): its Gauss-Markov statistics, its profile
with height, a gust, and the constant current of the paper bit for bit by default."""

import math

import numpy as np
import pytest

from dockctl.campaign.scenario import Scenario
from dockctl.sim.mission import simulate

# the robust variant holds station in a varying current (the paper's laws tumble within minutes)
HOVER = {
    "steps": "predock",
    "predock_hold": True,
    "record_rate_hz": 10.0,
    "control": {"variant": "robust"},
}
MEAN, DIRECTION = 0.3, 60.0


def _series(dt: float, seeds=range(4), duration=1500.0, tau=20.0):
    """Speed and direction of the current at a hovering vehicle, (seeds, samples) each."""
    s = Scenario(
        **HOVER,
        dt=dt,
        time_limit_s=duration,
        current={
            "speed": MEAN,
            "direction_deg": DIRECTION,
            "variation": {"tau_s": tau, "sigma_mps": 0.05, "sigma_direction_deg": 10.0},
        },
    )
    results = simulate([s] * len(seeds), list(seeds), record=True)
    assert all(r.outcome == "positioned" and r.end_time_s > duration - 1 for r in results)
    v = [np.hypot(r.trajectory["v_cx"], r.trajectory["v_cy"]) for r in results]
    psi = [np.degrees(np.arctan2(r.trajectory["v_cy"], r.trajectory["v_cx"])) for r in results]
    return np.array(v), np.array(psi)


def _autocorrelation(x: np.ndarray, lag: int) -> float:
    x = x - x.mean(axis=1, keepdims=True)
    return float((x[:, :-lag] * x[:, lag:]).mean() / x.var())


def _bartlett_sd(phi: float, lag: int, n: int) -> float:
    """Standard deviation of an AR(1) process's sample autocorrelation at lag over n samples
    (Bartlett's formula)."""
    return math.sqrt(
        ((1 + phi**2) * (1 - phi ** (2 * lag)) / (1 - phi**2) - 2 * lag * phi ** (2 * lag)) / n
    )


@pytest.mark.slow
@pytest.mark.parametrize("dt", [0.01, 0.005])
def test_the_current_s_gauss_markov_statistics_hold_at_any_step(dt):
    """Mean, stationary standard deviation and autocorrelation exp(-lag / tau) of speed and
    direction within three standard errors of 4 x 1500 s (75 correlation times a case),
    and the same when dt is halved."""
    v, psi = _series(dt)
    tau, T, n = 20.0, 4 * 1500.0, v.size
    phi = math.exp(-0.1 / tau)  # samples every 0.1 s
    for x, mean, sigma in ((v, MEAN, 0.05), (psi, DIRECTION, 10.0)):
        # an Ornstein-Uhlenbeck mean over T has the standard error sigma sqrt(2 tau / T),
        # its sample variance the relative one sqrt(2 tau / T)
        assert abs(x.mean() - mean) < 3 * sigma * math.sqrt(2 * tau / T)
        assert abs(x.var() / sigma**2 - 1) < 3 * math.sqrt(2 * tau / T)
        for lag_s in (5.0, 20.0, 40.0):
            lag = int(lag_s * 10)
            r = _autocorrelation(x, lag)
            assert abs(r - math.exp(-lag_s / tau)) < 3 * _bartlett_sd(phi, lag, n), lag_s


def test_sigma_zero_and_a_uniform_profile_give_the_constant_current_bit_for_bit():
    kw = {"current": {"speed": 0.3, "direction_deg": 150.0}, "time_limit_s": 60.0}
    quiet = {
        "current": {
            **kw["current"],
            "variation": {"tau_s": 5.0, "sigma_mps": 0.0},
            "profile": {"kind": "uniform"},
        },
        "time_limit_s": 60.0,
        "navigation": {"mode": "filtered"},
    }
    a, b = simulate(
        [Scenario(**kw, navigation={"mode": "filtered"}), Scenario(**quiet)], [7, 7], record=True
    )
    assert a.landing_offset_m == b.landing_offset_m and a.end_time_s == b.end_time_s
    for k in a.trajectory:
        np.testing.assert_array_equal(a.trajectory[k], b.trajectory[k], err_msg=k)
    assert np.all(a.trajectory["v_cx"] == a.current_n[0])


def test_the_power_law_profile_weakens_the_current_as_the_vehicle_descends():
    """V (h / h_ref)^(1/7) at the vehicle's height h above the seabed: its height above the
    platform plus the platform's 0.5 m, so that at touchdown the flow is not the seabed's
    no-slip zero; the mean itself 3 m above the seabed."""
    s = Scenario(
        current={"speed": 0.2, "direction_deg": 150.0, "profile": {"kind": "power_law"}},
        time_limit_s=100.0,
    )
    [r] = simulate([s], record=True)
    T = {k: v[r.trajectory["phase"] < 3] for k, v in r.trajectory.items()}  # held over a step
    h = s.platform.depth_m - T["z"] + 0.5
    V = np.hypot(T["v_cx"], T["v_cy"])
    assert r.outcome == "docked" and V[0] == pytest.approx(0.2 * (3.5 / 3.0) ** (1 / 7), rel=1e-9)
    for height in (3.0, 1.0, 0.55):
        k = int(np.argmin(np.abs(h - height)))
        assert abs(h[k] - height) < 0.02
        assert V[k] == pytest.approx(0.2 * (h[k] / 3.0) ** (1 / 7), rel=1e-12)
    assert V[-1] > 0.2 * (0.5 / 3.0) ** (1 / 7) * 0.99  # at touchdown: 77% of the DP plane's


def test_a_platform_on_the_seabed_meets_the_no_slip_zero_at_touchdown():
    s = Scenario(
        current={
            "speed": 0.2,
            "direction_deg": 150.0,
            "profile": {"kind": "power_law", "platform_height_m": 0.0},
        },
        time_limit_s=100.0,
    )
    [r] = simulate([s], record=True)
    T = {k: v[r.trajectory["phase"] < 3] for k, v in r.trajectory.items()}
    h = s.platform.depth_m - T["z"]
    V = np.hypot(T["v_cx"], T["v_cy"])
    np.testing.assert_allclose(V, 0.2 * (np.maximum(h, 0.0) / 3.0) ** (1 / 7), rtol=1e-12)
    assert V[-1] < 0.2 * (0.05 / 3.0) ** (1 / 7)


def test_a_gust_changes_the_mean_at_its_time():
    s = Scenario(
        **HOVER,
        time_limit_s=40.0,
        current={
            "speed": 0.2,
            "direction_deg": 0.0,
            "step": {"time_s": 20.0, "speed_change_mps": 0.1, "direction_change_deg": 90.0},
        },
    )
    [r] = simulate([s], record=True)
    T = r.trajectory
    before, after = T["t"] < 20.0 - 1e-9, T["t"] >= 20.0 - 1e-9
    np.testing.assert_allclose(T["v_cx"][before], 0.2, rtol=1e-12)
    np.testing.assert_allclose(T["v_cy"][after], 0.3, rtol=1e-12)
    assert np.abs(T["v_cx"][after]).max() < 1e-12
