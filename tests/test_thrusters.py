"""Thrusters (model.md sec. 2.2): allocation by the pseudo-inverse with rotation first,
limits, deadband and first-order lag; the paper's ideal forces unchanged by default."""

import json

import numpy as np
import pytest
from commands import cases, dockctl, refused, write

from dockctl.campaign.scenario import Scenario
from dockctl.sim.core.layout import SIGNALS, STATE
from dockctl.sim.core.thrusters import allocate
from dockctl.sim.mission import simulate
from dockctl.sim.pack import pack

ACTUATED = [0, 2, 3, 5]


def _allocator(**propulsion):
    c = pack([Scenario(propulsion={"model": "thrusters", **propulsion})])[0]
    s, sig = np.zeros(1, STATE)[0], np.zeros(1, SIGNALS)[0]
    tau6 = np.zeros(12)

    def run(tau_cmd, steps=1):
        sig["tau_cmd"][:] = tau_cmd
        for _ in range(steps):
            allocate(c, s, sig, tau6)
        return s["thrust"][: c["n_thr"]].copy(), tau6[:6].copy(), sig["saturated"].copy()

    run.state = s
    return c, run


def test_a_thruster_reaches_63_percent_of_its_command_at_one_time_constant():
    c, run = _allocator(time_constant_s=0.5)
    thrust, _, _ = run([20.0, 0.0, 0.0, 0.0], steps=round(0.5 / c["dt"]))
    assert thrust[0] == pytest.approx(10.0 * (1 - np.exp(-1.0)), rel=1e-9)  # 10 N each of two
    thrust, _, _ = run([20.0, 0.0, 0.0, 0.0], steps=round(5.0 / c["dt"]))
    assert thrust[0] == pytest.approx(10.0, rel=1e-4)


def test_a_command_inside_the_deadband_gives_no_force():
    _, run = _allocator(deadband_fraction=0.05)  # 1.5 N of a 30 N thruster
    thrust, tau6, _ = run([2.0, 0.0, 0.0, 0.0])  # 1 N each
    assert not thrust.any() and not tau6.any()
    thrust, tau6, _ = run([4.0, 0.0, 0.0, 0.0])  # 2 N each
    assert thrust[:2] == pytest.approx([2.0, 2.0]) and tau6[0] == pytest.approx(4.0)


def test_unsaturated_the_thrusters_deliver_the_demand():
    """B pinv(B) tau = tau on the commanded axes, nothing on sway and pitch, no flag."""
    c, run = _allocator()
    B = c["thr_B"][:, : c["n_thr"]]
    P = c["thr_pinv"][: c["n_thr"]]
    np.testing.assert_allclose(B[ACTUATED] @ P, np.eye(4), atol=1e-12)
    rng = np.random.default_rng(3)
    for _ in range(20):
        demand = rng.uniform(-1, 1, 4) * [15.0, 15.0, 2.5, 2.5]
        _, tau6, saturated = run(demand)
        np.testing.assert_allclose(tau6[ACTUATED], demand, atol=1e-12)
        assert tau6[1] == tau6[4] == 0.0 and not saturated.any()


def test_rotation_is_served_before_translation_when_a_thruster_saturates():
    """Full yaw with full surge: yaw is delivered, surge gets what the thrusters have left."""
    _, run = _allocator()
    thrust, tau6, saturated = run([60.0, 0.0, 0.0, 10.0])
    assert tau6[5] == pytest.approx(10.0) and 0 < tau6[0] < 60.0
    assert thrust.max() == pytest.approx(30.0) and thrust.min() >= -21.0 - 1e-12
    assert list(saturated) == [1.0, 0.0, 0.0, 0.0]
    _, tau6, _ = run([0.0, 0.0, 0.0, 10.0])  # one axis alone reaches the paper's bound
    assert tau6[5] == pytest.approx(10.0)
    _, tau6, saturated = run([0.0, 0.0, 0.0, 12.0])
    assert tau6[5] == pytest.approx(10.0) and saturated[3] == 1.0


def test_a_thruster_counts_saturated_where_its_share_of_the_demand_passes_its_limit():
    """Full yaw with full surge asks thruster 1 for 30 + 21 N, beyond its 30 N forward, and
    thruster 2 for 30 - 21 N, within; heave alone stays within the vertical ones."""
    _, run = _allocator()
    run([60.0, 0.0, 0.0, 10.0], steps=3)
    run([0.0, 40.0, 0.0, 0.0], steps=2)
    assert list(run.state["thr_sat_steps"][:4]) == [3.0, 0.0, 0.0, 0.0]
    assert list(run.state["thr_peak"][:4]) == pytest.approx([51.0, 9.0, 20.0, 20.0])


def test_ideal_propulsion_is_the_paper_s_and_lagless_thrusters_match_it():
    kw = {"current": {"speed": 0.3, "direction_deg": 150.0}, "time_limit_s": 80.0}
    ideal, explicit, thrusters = simulate(
        [
            Scenario(**kw),
            Scenario(**kw, propulsion={"model": "ideal", "time_constant_s": 0.4}),
            Scenario(**kw, propulsion={"model": "thrusters"}),
        ],
        [0, 0, 0],
        record=True,
    )
    assert ideal.end_time_s == explicit.end_time_s and ideal.outcome == "docked"
    assert not ideal.trajectory["thrust_1"].any()
    assert thrusters.outcome == "docked"
    assert thrusters.end_time_s == pytest.approx(ideal.end_time_s, abs=1e-9)
    T = thrusters.trajectory
    np.testing.assert_allclose(T["thrust_1"] + T["thrust_2"], T["tau_u"], atol=1e-9)


def test_a_layout_that_cannot_roll_is_a_located_error(tmp_path):
    f = write(
        tmp_path,
        """\
name: bad
base:
  propulsion:
    model: thrusters
    thrusters:
      - {position_m: [0, -0.2, 0], direction: [1, 0, 0]}
      - {position_m: [0, 0.2, 0], direction: [1, 0, 0]}
      - {position_m: [0, 0, 0], direction: [0, 0, 1]}
""",
    )
    assert refused(f) == f"{f}:6:7: base.propulsion.thrusters: the layout cannot produce roll"
    heaving_at_the_side = f.read_text().replace(
        "[0, 0, 0], direction: [0, 0, 1]", "[0, 0.2, 0], direction: [0, 0, 1]"
    )
    f.write_text(heaving_at_the_side)  # heave comes with a roll, and roll with a heave
    assert refused(f) == (
        f"{f}:6:7: base.propulsion.thrusters: the layout cannot produce heave or roll"
    )


def test_a_thruster_log_holds_each_thrust(tmp_path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    f = write(tmp_path, "name: t\nbase: {time_limit_s: 5, propulsion: {model: thrusters}}\n")
    r = dockctl("run", f, "-o", tmp_path / "run", "--logs", "all", "--no-report", "-q")
    assert r.returncode == 0  # no expectation: a timeout is not a failed run
    [log] = (tmp_path / "run" / "logs").glob("*.mcap")
    with open(log, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        msgs = [m for _, _, _, m in reader.iter_decoded_messages(topics=["/control/thrusters"])]
    assert len(msgs) > 200 and msgs[-1].thrust_1 + msgs[-1].thrust_2 != 0.0
    assert msgs[-1].thrust_5 == 0.0  # HOME-I has four


def test_summaries_report_each_thruster_s_saturation(tmp_path):
    """Rows and aggregates add one saturation entry a thruster where there are thrusters, the
    CSV a column each, an expectation may name one, and one the campaign lacks fails."""
    f = write(
        tmp_path,
        """\
name: t
base: {time_limit_s: 8, current: {speed: 0.5}, start: {x: -12}}
sweep: {propulsion.model: [ideal, thrusters]}
expect:
  max_saturated_fraction: {thruster_1: 1.0, thruster_6: 0.5}
""",
    )
    r = dockctl("run", f, "-o", tmp_path / "run", "--logs", "none", "--no-report")
    assert r.returncode == 1
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    ideal, thrusters = cases(tmp_path / "run")
    axes = ["tau_u", "tau_w", "tau_p", "tau_r"]
    assert list(ideal["saturation"]) == axes
    assert list(thrusters["saturation"]) == axes + [f"thruster_{j}" for j in range(1, 5)]
    sat = summary["aggregate"]["saturation"]
    assert sat["thruster_1"]["cases_saturated"] + sat["thruster_2"]["cases_saturated"] == 1
    assert "max saturated fraction: tau_u" in r.stdout and "thruster_4 0.0%" in r.stdout
    assert "energy: p50 " in r.stdout and ideal["energy_j"] > 0 and thrusters["energy_j"] > 0
    by_name = {e["name"]: e for e in summary["expectations"]}
    assert by_name["thruster_1_saturated_fraction"]["ok"]
    assert by_name["thruster_6_saturated_fraction"]["reason"] == (
        "thruster_6_saturated_fraction: no value to compare "
        "(no case has thruster_6: its propulsion has fewer thrusters or none)"
    )
    assert dockctl("report", tmp_path / "run", "--csv", tmp_path / "c.csv").returncode == 1
    header = (tmp_path / "c.csv").read_text().splitlines()[0].split(",")  # read back, failing
    assert "thruster_1.fraction" in header and "thruster_8.peak_command" in header


@pytest.mark.parametrize("V", [0.1, 0.3])
def test_the_propulsive_energy_of_a_hover_is_the_drag_s_work(V):
    """Holding station 200 s into a current V the thrust works against the drag d_u u_r with
    u_r = V: E = d_u V^2 T (HOME-I's d_u = 8 N s/m), by the axes' |tau nu| with ideal
    propulsion and by each thruster's |f B_j . nu| with thrusters, which then agree."""
    kw = {
        "steps": "predock",
        "predock_hold": True,
        "time_limit_s": 200.0,
        "start": {"x": 0.0, "y": 0.0, "heading_deg": 180.0},
        "current": {"speed": V},
        "control": {"variant": "robust"},
        "observer": {"initial_current": [V, 0.0]},
    }
    ideal, thrusters = simulate(
        [Scenario(**kw), Scenario(**kw, propulsion={"model": "thrusters"})], [0, 0]
    )
    assert ideal.outcome == thrusters.outcome == "positioned"
    assert ideal.energy_j == pytest.approx(8.0 * V**2 * 200.0, rel=0.03)
    assert thrusters.energy_j == pytest.approx(ideal.energy_j, rel=1e-6)


def test_a_deadband_that_swallows_the_last_centimetres_of_descent_does_not_stop_the_landing():
    """R14: below level_height the heave demand of a slow final descent is 2 x 1.9 N, inside a
    deadband of 7.5% of 30 N a thruster; without the push the vehicle hovered 2.6 cm above
    the pad until the time limit. With it, it lands within seconds of a vehicle without one."""
    kw = {
        "time_limit_s": 200.0,
        "record_rate_hz": 10.0,
        "current": {"speed": 0.1, "direction_deg": 180.0},
        "control": {"variant": "robust", "level_height_m": 0.1, "touchdown_speed_mps": 0.1},
    }
    clean, deadband = simulate(
        [
            Scenario(**kw, propulsion={"model": "thrusters"}),
            Scenario(**kw, propulsion={"model": "thrusters", "deadband_fraction": 0.075}),
        ],
        [1, 1],
        record=True,
    )
    assert clean.outcome == deadband.outcome == "docked"
    assert deadband.time_to_dock_s < clean.time_to_dock_s + 10.0
    T = deadband.trajectory
    low = T["t"][20.0 - T["z"] < 0.1]  # below level_height: the push's centimetres
    assert low[-1] - low[0] < 5.0
    assert deadband.touchdown_speed_mps < 0.1
