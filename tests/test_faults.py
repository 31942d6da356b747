"""Faults on a schedule (model.md sec. 7.1): a thruster that weakens, outages of the USBL, the
DVL and the camera, drawable like any field, each in the log's /events at its time."""

from __future__ import annotations

import json

import numpy as np
import pytest
from commands import dockctl, refused, write
from mcap.reader import make_reader

from dockctl.campaign.scenario import Scenario
from dockctl.sim.core.layout import SIGNALS, STATE
from dockctl.sim.core.thrusters import allocate
from dockctl.sim.pack import pack

HALF = {"thruster": {"start_s": 1.0, "duration_s": 1.0, "thruster": 1, "efficiency": 0.5}}


def test_a_thruster_fault_weakens_its_thruster_while_it_holds():
    """20 N of surge on two 10 N thrusters: 20 N before and after the fault, 15 N while
    thruster 1 delivers half of its thrust."""
    c = pack([Scenario(propulsion={"model": "thrusters"}, faults=HALF)])[0]
    s, sig, tau6 = np.zeros(1, STATE)[0], np.zeros(1, SIGNALS)[0], np.zeros(12)
    sig["tau_cmd"][:] = (20.0, 0.0, 0.0, 0.0)
    delivered = []
    for t in (0.5, 1.5, 2.5):
        s["k"] = round(t / c["dt"])
        allocate(c, s, sig, tau6)
        delivered.append(tau6[0])
    assert delivered == pytest.approx([20.0, 15.0, 20.0])


def test_outages_join_their_sensor_s_and_active_chooses_which_faults_hold():
    outages = {"usbl": {"start_s": 10.0, "duration_s": 20.0}, "camera": {"start_s": 50.0}}
    c = pack([Scenario(navigation={"mode": "filtered"}, faults=outages)])[0]
    assert c["n_drop_windows"][0] == 1 and list(c["drop_windows"][0, 0]) == [10.0, 30.0]
    assert c["n_cam_outages"] == 1 and list(c["cam_outages"][0]) == [50.0, np.inf]
    only = pack([Scenario(faults={**outages, "active": "camera"})])[0]
    assert only["n_drop_windows"][0] == 0 and only["n_cam_outages"] == 1
    none = pack([Scenario(faults={**outages, "active": "none"})])[0]
    assert none["n_drop_windows"][0] == none["n_cam_outages"] == 0


def test_each_fault_appears_in_the_log_s_events_at_its_time(tmp_path):
    f = write(
        tmp_path,
        """\
name: faults
base:
  time_limit_s: 12
  propulsion: {model: thrusters}
  navigation: {mode: filtered}
  faults:
    usbl: {start_s: 2, duration_s: 3}
    thruster: {start_s: 4, thruster: 2, efficiency: 0.5}
""",
    )
    r = dockctl("run", f, "-o", tmp_path / "run", "--logs", "all", "--no-report")
    assert r.returncode == 0, r.stdout + r.stderr
    [log] = (tmp_path / "run" / "logs").glob("*.mcap")
    with open(log, "rb") as fh:
        reader = make_reader(fh)
        events = {
            json.loads(m.data)["message"]: m.log_time
            for _, _, m in reader.iter_messages(topics=["/events"])
        }
    start = events["start"]
    assert events["fault: USBL outage begins"] - start == 2_000_000_000
    assert events["fault: USBL outage ends"] - start == 5_000_000_000
    assert events["fault: thruster 2 at 0.5 efficiency begins"] - start == 4_000_000_000
    assert not any(e.startswith("fault: thruster 2 at 0.5 efficiency ends") for e in events)


def test_faults_are_drawn_like_any_field(tmp_path):
    """Which fault a case meets, and when, drawn per case: 30% of the cases meet one."""
    f = write(
        tmp_path,
        """\
name: drawn
base:
  faults: {usbl: {start_s: 0, duration_s: 10}, camera: {start_s: 0, duration_s: 3}}
monte_carlo:
  cases: 400
  params:
    faults.active: {dist: choice, values: [none, usbl, camera], weights: [7, 1.5, 1.5]}
    faults.usbl.start_s: {dist: uniform, low: 20, high: 120}
""",
    )
    r = dockctl("cases", f, "--json")
    assert r.returncode == 0, r.stderr
    cases = json.loads(r.stdout)["cases"]
    active = [c["values"]["faults.active"] for c in cases]
    assert 0.24 < sum(a != "none" for a in active) / len(active) < 0.36
    assert all(20 <= c["values"]["faults.usbl.start_s"] <= 120 for c in cases)


def test_a_thruster_fault_without_thrusters_is_a_located_error(tmp_path):
    f = write(tmp_path, "name: bad\nbase:\n  faults: {thruster: {start_s: 5}}\n")
    assert refused(f) == (
        f"{f}:3:22: base.faults.thruster: a thruster fault needs propulsion.model: thrusters"
    )


def test_a_thruster_fault_names_a_thruster_of_the_vehicle_s_layout(tmp_path):
    """HOME-I's file has four thrusters: a fault on a sixth is refused where it is named."""
    f = write(
        tmp_path,
        """\
name: bad
base:
  propulsion: {model: thrusters}
  faults: {thruster: {start_s: 5, thruster: 6}}
""",
    )
    assert refused(f) == f"{f}:4:45: base.faults.thruster.thruster: no thruster 6 in a layout of 4"
