import numpy as np
import pytest
from conftest import PAPER_DOCKING

from dockctl.campaign.paths import with_overrides
from dockctl.campaign.scenario import Scenario
from dockctl.sim.core.channels import CHANNEL_NAMES
from dockctl.sim.mission import simulate, simulate_packed
from dockctl.sim.pack import pack


def mixed_batch(n=50):
    rng = np.random.default_rng(3)
    out = []
    for i in range(n):
        steps = ("both", "predock", "docking")[i % 3]
        start = (
            {"x": float(rng.uniform(-1, 1)), "y": float(rng.uniform(-1, 1))}
            if steps == "docking"
            else {"x": float(rng.uniform(-12, -5)), "y": float(rng.uniform(-3, 3))}
        )
        out.append(
            Scenario(
                steps=steps,
                start=start,
                current={
                    "speed": float(rng.uniform(0, 0.4)),
                    "direction_deg": float(rng.uniform(-180, 180)),
                },
                vehicle={"mass_error": float(rng.uniform(-0.1, 0.1))},
                camera={"pixel_noise_px": float(rng.choice([0.0, 0.5]))},
                noise={"position_m": float(rng.choice([0.0, 0.01]))},
                time_limit_s=20.0,
            )
        )
    return out


def same_bits(a, b) -> None:
    """Two CaseResults are identical to the bit, trajectories included."""
    for name, va in vars(a).items():
        vb = getattr(b, name)
        if name == "trajectory":
            if va is None or vb is None:
                continue
            for ch in CHANNEL_NAMES:
                np.testing.assert_array_equal(va[ch], vb[ch], err_msg=ch)
        elif isinstance(va, np.ndarray):
            np.testing.assert_array_equal(va, vb, err_msg=name)
        else:
            assert va == vb, name


def test_a_case_is_the_same_alone_and_inside_a_mixed_batch():
    cases = mixed_batch()
    seeds = list(range(100, 150))
    together = simulate(cases, seeds=seeds, record=True)
    unrecorded = simulate(cases, seeds=seeds)
    for i in (0, 7, 20, 49):
        [alone] = simulate([cases[i]], seeds=[seeds[i]], record=True)
        same_bits(alone, together[i])
        same_bits(alone, unrecorded[i])  # recording changes no number


def test_maxima_include_the_final_state():
    """Running maxima see every state, the touchdown state included: with a record row every
    step they equal the recorded trajectory's."""
    s = Scenario(current={"speed": 0.2, "direction_deg": -30.0}, record_rate_hz=100.0)
    [r] = simulate([s], record=True)
    assert r.outcome == "docked"
    phi = np.abs(r.trajectory["phi"])
    assert r.max_roll_rad == phi.max() == phi[-1]  # the largest roll is at touchdown


def test_same_seed_same_noise_other_seed_other_noise():
    s = with_overrides(PAPER_DOCKING, {"camera.pixel_noise_px": 1.0, "time_limit_s": 3.0})
    a, b, c = simulate([s, s, s], seeds=[1, 1, 2], record=True)
    np.testing.assert_array_equal(a.trajectory["e_v"], b.trajectory["e_v"])
    assert not np.array_equal(a.trajectory["e_v"], c.trajectory["e_v"])


def test_finished_cases_are_frozen():
    short = with_overrides(PAPER_DOCKING, {"time_limit_s": 2.0})
    long = with_overrides(PAPER_DOCKING, {"time_limit_s": 6.0})
    r_short, r_long = simulate([short, long], record=True)
    assert r_short.outcome == "timeout" and r_short.end_time_s == pytest.approx(2.0)
    assert r_short.trajectory["t"][-1] == pytest.approx(2.0)
    assert r_long.trajectory["t"][-1] == pytest.approx(6.0)
    assert len(r_short.trajectory["t"]) == 101  # 0..1.98 s at 50 Hz plus the final state


def test_step1_only_ends_positioned_when_the_switch_condition_holds():
    s = Scenario(steps="predock", current={"speed": 0.2, "direction_deg": 30.0})
    [r] = simulate([s])
    assert r.outcome == "positioned" and r.success
    assert 30 < r.end_time_s < 45
    assert r.time_to_dock_s is None


def test_failure_reasons_at_touchdown():
    cases = [
        with_overrides(PAPER_DOCKING, change)
        for change in (
            {"success.landing_offset_m": 1e-5},
            {"success.touchdown_speed_mps": 0.01},
            {"success.tilt_rad": 1e-5},
            {"time_limit_s": 5.0},
        )
    ]
    outcomes = [r.outcome for r in simulate(cases)]
    assert outcomes == ["missed_platform", "hard_landing", "tilted_landing", "timeout"]


def test_a_diverging_case_ends_with_its_last_finite_state():
    # valid scenarios cannot diverge (every actuator saturates), so give the case a plant
    # with negative damping, which no scenario can express
    consts = pack([PAPER_DOCKING])
    consts[0]["D"] = -200.0
    [bad] = simulate_packed(consts, [0], record=True)
    assert bad.outcome == "diverged" and not bad.success
    assert 0 < bad.diverged_step < 300
    assert bad.end_time_s == pytest.approx(bad.diverged_step * 0.01)
    assert np.isfinite(np.column_stack(list(bad.trajectory.values()))).all()
    state = ("x", "y", "z", "phi", "theta", "psi", "u_r", "v_r", "w", "p", "q", "r")
    last = [bad.trajectory[ch][-1] for ch in state]
    np.testing.assert_array_equal(bad.final_state, last)  # the last row is the last state


def test_a_tumbling_vehicle_diverges_at_90_degrees_of_pitch():
    # pitched up 89 deg and still pitching: the Euler angles reach their singularity
    consts = pack([Scenario(steps="predock", time_limit_s=5.0)])
    consts[0]["x0"][4], consts[0]["x0"][10] = np.radians(89.0), 2.0
    [tumbler] = simulate_packed(consts, [0], record=False)
    assert tumbler.outcome == "diverged" and tumbler.diverged_step < 10


def test_saturation_statistics():
    # a stiff heave loop pushes tau_w onto its 60 N bound at the start of the descent
    stiff = with_overrides(
        PAPER_DOCKING, {"docking.k_tw": 150.0, "time_limit_s": 5.0, "record_rate_hz": 100.0}
    )
    [r] = simulate([stiff], record=True)
    s, tr = r.saturation["tau_w"], r.trajectory
    assert s.peak_command == pytest.approx(np.abs(tr["tau_w_cmd"]).max(), rel=1e-9)
    assert s.peak_command > 60.0
    assert np.abs(tr["tau_w"]).max() == pytest.approx(60.0)  # the plant gets the bound
    assert 0 < s.duration_s < 1.0
    assert s.fraction == pytest.approx(s.duration_s / 5.0, rel=1e-6)
    assert r.saturation["tau_r"].fraction == 0.0


def test_slower_camera_frames_do_not_make_alpha_dot_spike():
    fast = with_overrides(PAPER_DOCKING, {"time_limit_s": 8.0, "record_rate_hz": 100.0})
    slow = with_overrides(fast, {"camera.frame_rate_hz": 10.0})
    r_fast, r_slow = simulate([fast, slow], record=True)
    assert r_slow.outcome == r_fast.outcome == "timeout"
    t = r_fast.trajectory["t"]
    after = t > 0.5  # the first step of the phase starts every alpha from rest
    for ch in ("alpha_p", "alpha_w", "alpha_u2"):
        d_fast = np.abs(np.diff(r_fast.trajectory[ch]))[after[1:]].max()
        d_slow = np.abs(np.diff(r_slow.trajectory[ch]))[after[1:]].max()
        assert d_slow < 3 * d_fast + 1e-4, ch
    np.testing.assert_allclose(
        r_slow.trajectory["e_v"][-1], r_fast.trajectory["e_v"][-1], atol=5e-3
    )
    # between frames the target counts as seen while the last frame saw it
    assert (r_slow.trajectory["target_seen"][t < 7.9] == 1).all()


def test_lateral_deviation_and_roll_metrics(predock_run):
    assert predock_run.max_lateral_deviation_m == pytest.approx(1.06, abs=0.06)
    assert predock_run.max_roll_rad < 0.02
