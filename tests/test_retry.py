"""Abort and retry (docs/robust.md R11): a descent that goes wrong is abandoned, the vehicle
climbs back to the DP plane, holds, and descends again; rows, summaries and logs say so."""

from __future__ import annotations

import json

import numpy as np
import yaml
from commands import cases, dockctl, write
from mcap.reader import make_reader

from dockctl.campaign.scenario import Scenario
from dockctl.sim.mission import simulate

# the robust variant with at_sea.yaml's step 2, in the main job's 0.2 m/s current at 150 deg;
# its descent passes 1 m above the platform at 44.2 s
CONTROL = (
    "{variant: robust, max_roll_rad: 0.12, k_roll: 1.0, level_height_m: 0.1, "
    "k_lat_docking: 0.5, k_roll_lateral: 6, touchdown_speed_mps: 0.1, max_attempts: 2}"
)
CAMPAIGN = f"""\
name: retry
base:
  time_limit_s: 200
  current: {{speed: 0.2, direction_deg: 150}}
  control: {CONTROL}
sweep:
  camera.outages_s: [[], [[44.2, 48.2]]]
"""


def _control() -> dict:
    return yaml.safe_load(CONTROL)


def test_a_descent_that_loses_the_target_at_1_m_climbs_back_and_docks_on_the_second(tmp_path):
    """A 4 s camera blackout from 1 m of height: the descent is abandoned as the target stays
    lost (2 s) above the blind height, the vehicle climbs back to the DP plane, switches again
    and docks; with one attempt the same case ends target_lost. The log shows both descents,
    the summary the share docked within each number of descents."""
    f = write(tmp_path, CAMPAIGN)
    r = dockctl("run", f, "-o", tmp_path / "run", "--logs", "all", "--no-report")
    assert r.returncode == 0, r.stdout + r.stderr
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    clear, blacked = cases(tmp_path / "run")
    assert (clear["outcome"], clear["attempts"]) == ("docked", 1)
    assert (blacked["outcome"], blacked["attempts"]) == ("docked", 2)
    assert blacked["landing_offset_m"] < 0.05
    assert summary["aggregate"]["docked_by_attempt"] == {"1": 1, "2": 1}
    assert "docked within 1 descent 50.0%, within 2 descents 100.0%" in r.stdout
    times = summary["aggregate"]["time_to_dock_by_attempt"]
    assert times["2"] > times["1"] + 30  # the retry's climb, hold and second descent
    assert f"median time to dock: {times['1']:.1f} s on descent 1, " in r.stdout
    with open(tmp_path / "run" / blacked["log"], "rb") as fh:
        reader = make_reader(fh)
        events = [
            json.loads(m.data)["message"] for _, _, m in reader.iter_messages(topics=["/events"])
        ]
    abandoned = "descent 1 abandoned (target lost): climbing back to the DP plane"
    assert abandoned in events and "switch to step 2, descent 2" in events
    assert events.index(abandoned) < events.index("switch to step 2, descent 2")
    one = Scenario(
        time_limit_s=200.0,
        current={"speed": 0.2, "direction_deg": 150.0},
        control={**_control(), "max_attempts": 1},
        camera={"outages_s": [[44.2, 48.2]]},
    )
    [single] = simulate([one])
    assert (single.outcome, single.attempts) == ("target_lost", 1)


def test_between_descents_the_vehicle_climbs_back_to_the_dp_plane():
    s = Scenario(
        time_limit_s=200.0,
        current={"speed": 0.2, "direction_deg": 150.0},
        control=_control(),
        camera={"outages_s": [[44.2, 48.2]]},
    )
    [r] = simulate([s], record=True)
    T = r.trajectory
    back = np.flatnonzero((T["phase"][1:] == 1) & (T["phase"][:-1] == 2))[0] + 1
    again = np.flatnonzero((T["phase"][1:] == 2) & (T["phase"][:-1] == 1))[-1] + 1
    h = 20.0 - T["z"]
    assert h[back] < 1.5 and h[again] > 2.9  # from about 1 m up to the DP plane (3 m)
    assert set(T["attempt"][back:again]) == {1.0} and T["attempt"][-1] == 2.0
    assert T["abort_reason"][again] == 1.0  # target lost


def test_an_offset_past_its_limit_abandons_the_descent_while_attempts_are_left():
    """abort_offset_m of 1 mm: every descent passes it below abort_height, so the first is
    abandoned for its offset and the last, with no attempt left, lands as it can."""
    s = Scenario(
        time_limit_s=300.0,
        current={"speed": 0.2, "direction_deg": 150.0},
        control={**_control(), "abort_offset_m": 0.001},
    )
    [r] = simulate([s], record=True)
    assert r.attempts == 2 and r.outcome == "docked"
    T = r.trajectory
    assert 2.0 in set(T["abort_reason"])  # offset
