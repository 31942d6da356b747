"""A case's margins to its limits (model.md sec. 7.2): their values, their signs against the
judgement (at the limit itself too), the cases table and the summary."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from commands import dockctl
from conftest import PAPER_DOCKING
from pyarrow import parquet as pq

from dockctl.campaign.paths import with_overrides
from dockctl.campaign.scenario import Scenario
from dockctl.sim.mission import simulate, simulate_packed
from dockctl.sim.pack import pack
from dockctl.sim.result import MARGINS, least_margin
from dockctl.sim.row import Margins, case_row

LANDING = ("offset", "speed", "tilt", "time")


def test_the_row_names_every_margin():
    assert tuple(Margins.__annotations__) == MARGINS


def test_a_docked_case_has_each_margin_of_its_limits():
    [r] = simulate([PAPER_DOCKING])
    assert r.outcome == "docked"
    m, x, ok = r.margins, r.final_state, PAPER_DOCKING.success
    assert m["offset"] == (ok.landing_offset_m - r.landing_offset_m) / ok.landing_offset_m
    assert m["speed"] == (ok.touchdown_speed_mps - r.touchdown_speed_mps) / ok.touchdown_speed_mps
    assert m["tilt"] == (ok.tilt_rad - max(abs(x[3]), abs(x[4]))) / ok.tilt_rad
    T = PAPER_DOCKING.time_limit_s
    assert m["time"] == pytest.approx((T - r.time_to_dock_s) / T, rel=1e-12)
    tilt = max(r.max_roll_rad, r.max_pitch_rad)
    assert m["envelope"] == pytest.approx(1 - tilt / ok.max_attitude_rad, rel=1e-12)
    assert all(0 < v < 1 for v in m.values())
    assert least_margin(m) == min(m.values())


@pytest.mark.parametrize(
    "change, outcome, negative",
    [
        ({"success.landing_offset_m": 1e-5}, "missed_platform", "offset"),
        ({"success.touchdown_speed_mps": 0.01}, "hard_landing", "speed"),
        ({"success.tilt_rad": 1e-5}, "tilted_landing", "tilt"),
        ({"success.max_attitude_rad": 1e-3}, "tumbled", "envelope"),
    ],
)
def test_a_failure_is_negative_in_the_margin_of_the_limit_it_broke(change, outcome, negative):
    [r] = simulate([with_overrides(PAPER_DOCKING, change)])
    assert r.outcome == outcome
    assert r.margins[negative] < 0
    assert least_margin(r.margins) < 0
    if outcome == "tumbled":  # just past the envelope, above the platform: no landing
        assert -1 < r.margins["envelope"] < 0
        assert [r.margins[k] for k in LANDING] == [None] * 4


def test_a_timeout_says_how_much_of_the_descent_was_left():
    s = with_overrides(PAPER_DOCKING, {"time_limit_s": 5.0})
    [r] = simulate([s])
    assert r.outcome == "timeout"
    z_p = s.platform.depth_m
    z_0 = z_p - s.platform.z_r + s.start.depth_offset
    assert r.margins["time"] == pytest.approx(-(z_p - r.final_state[2]) / (z_p - z_0), rel=1e-12)
    assert -1 < r.margins["time"] < 0  # it had started down
    assert [r.margins[k] for k in ("offset", "speed", "tilt")] == [None] * 3
    [held] = simulate([with_overrides(s, {"time_limit_s": 0.5})])
    assert r.margins["time"] > held.margins["time"]  # further down: closer to docking


def test_the_sign_is_the_judgement_at_the_limit_itself():
    """A limit set to exactly the value judged docks with a margin of 0; the next float
    below misses with a negative margin."""
    [r] = simulate([PAPER_DOCKING])
    limit = r.landing_offset_m
    for L, outcome in ((limit, "docked"), (np.nextafter(limit, 0.0), "missed_platform")):
        [again] = simulate([with_overrides(PAPER_DOCKING, {"success.landing_offset_m": L})])
        assert again.landing_offset_m == limit and again.outcome == outcome
        assert (again.margins["offset"] >= 0) == (outcome == "docked")
        assert (least_margin(again.margins) >= 0) == again.success
        assert (again.margins["offset"] == 0) == (outcome == "docked")


def test_a_diverged_case_and_a_case_without_envelope():
    consts = pack([PAPER_DOCKING])
    consts[0]["D"] = -200.0  # no scenario can diverge: a plant no scenario can express
    [bad] = simulate_packed(consts, [0], record=False)
    assert bad.outcome == "diverged"
    assert set(bad.margins.values()) == {None} and least_margin(bad.margins) is None
    [free] = simulate([with_overrides(PAPER_DOCKING, {"success.max_attitude_rad": None})])
    assert free.margins["envelope"] is None and free.outcome == "docked"
    assert least_margin(free.margins) == min(free.margins[k] for k in LANDING)


def test_a_positioned_case_has_only_the_envelope():
    [r] = simulate([Scenario(steps="predock", time_limit_s=200.0)])
    assert r.outcome == "positioned"
    assert [r.margins[k] for k in LANDING] == [None] * 4
    assert 0 < least_margin(r.margins) == r.margins["envelope"]


def test_rows_round_the_margins_and_keep_their_sign():
    s = with_overrides(PAPER_DOCKING, {"success.tilt_rad": 1e-5})
    [r] = simulate([s])
    row = case_row("c0000", {}, 0, r, None)
    assert row["margin"] == min(row["margins"][k] for k in LANDING + ("envelope",))
    assert row["margin"] < 0 and row["margins"]["tilt"] == row["margin"]
    assert math.isclose(row["margins"]["offset"], r.margins["offset"], rel_tol=1e-11)


def test_the_table_and_the_summary_carry_the_margins(tmp_path):
    out = tmp_path / "r"
    scenario = tmp_path / "c.yaml"
    scenario.write_text(
        "name: margins\nbase: {steps: docking, start: {x: 0.5, y: 0.5}, current: {speed: 0}}\n"
        "sweep: {success.tilt_rad: [0.00001, 0.35]}\nexpect: {min_success_rate: 1}\n"
    )
    res = dockctl("run", str(scenario), "-o", str(out), "--no-report", "-j", "1")
    assert res.returncode == 1  # the first case lands tilted
    t = pq.read_table(out / "cases.parquet")
    names = t.schema.names
    at = names.index("diverged_step") + 1
    assert names[at : at + len(MARGINS)] == [f"margin.{m}" for m in MARGINS]
    rows = t.to_pylist()
    assert [r["outcome"] for r in rows] == ["tilted_landing", "docked"]
    assert rows[0]["margin"] == rows[0]["margin.tilt"] < 0 < rows[1]["margin"]
    assert rows[1]["margin"] == min(rows[1][f"margin.{m}"] for m in MARGINS)
    summary = json.loads((out / "summary.json").read_text())
    stats = summary["aggregate"]["margin"]
    assert stats["min"] == rows[0]["margin"] and set(stats) == {"min", "p1", "p5", "p50"}
    [failed] = summary["failed_cases"]
    assert failed["margins"]["tilt"] == rows[0]["margin.tilt"]
    assert f"least margin: min {rows[0]['margin']:.3f}, " in res.stdout


def test_a_table_of_the_format_before_the_margins_is_named_so(tmp_path):
    out = tmp_path / "r"
    dockctl("run", "scenarios/smoke.yaml", "-o", str(out), "--no-report", "-j", "1")
    table = pq.read_table(out / "cases.parquet")
    meta = json.loads(table.schema.metadata[b"dockctl"])
    old = table.drop_columns([f"margin.{m}" for m in MARGINS] + ["margin"])
    old = old.replace_schema_metadata({"dockctl": json.dumps({**meta, "format": 1})})
    pq.write_table(old, out / "cases.parquet")
    res = dockctl("report", str(out))
    assert res.returncode == 2
    assert res.stderr.strip() == (
        f"{out / 'cases.parquet'}: not a dockctl cases table (written by another dockctl "
        "(table format 1, this one reads 3))"
    )
