"""dockctl boundary: the sequential search on known boundaries (a logistic test model in place
of the simulation), and the command on a small campaign."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from commands import dockctl, write

from dockctl.search.boundary import Search, grid_runs, search_all

pytestmark = pytest.mark.slow  # searches of many runs


def logistic(v0: float, s0: float, rises: bool = False):
    """Success with probability 1 / (1 + exp((v - v0) / s0)) (or rising), and its crossings."""

    def p(v: float) -> float:
        z = (v - v0) / s0
        return 1 / (1 + math.exp(-z if rises else z))

    def crossing(level: float) -> float:
        logit = math.log(level / (1 - level))
        return v0 + s0 * logit if rises else v0 - s0 * logit

    return p, crossing


def searched(p, rng, lo=0.0, hi=0.8, res=0.05, **kw) -> dict:
    s = [Search(lo, hi, res, **kw)]
    search_all(s, lambda todo: [int((rng.random(n) < p(v)).sum()) for _, v, n in todo])
    return s[0].result()


def test_a_known_boundary_lies_in_its_intervals_with_fewer_runs_than_a_grid():
    """A boundary at 0.73 of width 0.02 (success 0.9 at 0.686), searched 100 times at a
    resolution of 0.05: each crossing's 95% interval holds it about as often as it should,
    and no search takes the runs of a grid at that resolution with 50 runs a value."""
    p, crossing = logistic(0.73, 0.02)
    rng = np.random.default_rng(7)
    held = {0.5: 0, 0.9: 0}
    runs = []
    for _ in range(100):
        r = searched(p, rng)
        runs.append(r["runs"])
        assert r["falls"]
        for c in r["crossings"]:
            held[c["level"]] += c["ci95"][0] <= crossing(c["level"]) <= c["ci95"][1]
            assert c["ci95"][1] - c["ci95"][0] <= 0.05 or r["runs"] > 480
    assert min(held.values()) >= 85  # measured: 94 of 100 at each level
    assert max(runs) < grid_runs(0.0, 0.8, 0.05, 50) / 4  # 850 runs
    assert np.median(runs) <= 110


def test_a_rising_boundary_and_one_beyond_the_range():
    p, crossing = logistic(0.3, 0.05, rises=True)
    r = searched(p, np.random.default_rng(1))
    assert not r["falls"]
    for c in r["crossings"]:
        assert c["ci95"][0] <= crossing(c["level"]) <= c["ci95"][1]
    always = searched(lambda v: 0.995, np.random.default_rng(2))
    assert [c["beyond"] for c in always["crossings"]] == ["above", "above"]
    assert always["runs"] <= 60  # settled after the first batches


def test_runs_gather_near_the_crossings():
    p, crossing = logistic(0.5, 0.01)
    r = searched(p, np.random.default_rng(3), res=0.02)
    near = sum(e["runs"] for e in r["evaluated"] if abs(e["value"] - 0.5) <= 0.05)
    assert near >= 0.6 * r["runs"]
    assert [e["value"] for e in r["evaluated"]][:1] == [0.0] and r["evaluated"][-1]["value"] == 0.8


CAMPAIGN = """
name: bnd
seed: 5
base: {steps: docking, start: {x: 0.5, y: 0.5}, current: {speed: 0.0}, time_limit_s: 30}
sweep:
  success.landing_offset_m: [0.0002, 0.0004, 0.0006, 0.0008, 0.001, 0.0012]
  camera.pixel_noise_px: [0.5, 2.0]
monte_carlo:
  cases: 20
  params:
    start.x: {dist: uniform, low: -1.0, high: 1.0}
"""


@pytest.fixture(scope="module")
def searched_campaign(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("boundary")
    f = write(tmp, CAMPAIGN)
    r = dockctl("boundary", f, "--axis", "success.landing_offset_m", "-j", "1", "-o", tmp / "b")
    assert r.returncode == 0, r.stderr
    return f, tmp, r


def test_the_command_searches_each_point_of_the_other_axes(searched_campaign):
    f, tmp, r = searched_campaign
    doc = json.loads((tmp / "b" / "boundary.json").read_text())
    assert (doc["axis"], doc["range"], doc["resolution"]) == (
        "success.landing_offset_m",
        [0.0002, 0.0012],
        0.0002,
    )
    assert [p["at"] for p in doc["points"]] == [
        {"camera.pixel_noise_px": 0.5},
        {"camera.pixel_noise_px": 2.0},
    ]
    noisy, quiet = doc["points"][1]["crossings"][0], doc["points"][0]["crossings"][0]
    assert noisy["value"] > quiet["value"]  # more pixel noise, larger landing offsets
    assert doc["runs"] == sum(p["runs"] for p in doc["points"]) < doc["grid_runs"] == 2 * 6 * 20
    lines = r.stdout.splitlines()
    assert lines[0] == (
        f"success of {f} along success.landing_offset_m, 0.0002 to 0.0012, resolution 0.0002"
    )
    assert lines[1].split() == ["camera.pixel_noise_px", "p", "0.5", "at", "(95%", "CI)",
                                "p", "0.9", "at", "(95%", "CI)", "runs"]  # fmt: skip
    assert lines[-1] == (
        f"{doc['runs']} runs; a grid of the same resolution, with 20 runs a value (the "
        f"campaign's draws): 240"
    )
    page = (tmp / "b" / "boundary.html").read_text()
    assert page.startswith("<!DOCTYPE html>") and 'alt="Crossings of the success levels"' in page
    again = dockctl("boundary", f, "--axis", "success.landing_offset_m", "-j", "2", "--json")
    assert json.loads(again.stdout) == doc  # the same runs on any number of workers


@pytest.mark.parametrize(
    "args, message",
    [
        (["--axis", "camera.fit"], "--axis camera.fit: not a numeric scenario field"),
        (["--axis", "start.y"], "--range LO,HI: start.y is not swept by bnd: give its range"),
        (["--axis", "start.y", "--range", "1,0"], "--range 1,0: LO must be below HI"),
        (["--axis", "start.y", "--range", "a"], "--range a: two numbers, LO,HI"),
        (["--axis", "current.speed", "--range", "0,0.5", "--levels", "0.5,1"],
         "--levels 0.5,1: probabilities between 0 and 1, such as 0.5,0.9"),
        (["--axis", "current.speed", "--range", "0,0.5", "--over", "speed=1"],
         "--over speed=1: PATH=V1,V2,... of another scenario field"),
        (["--axis", "current.speed", "--range", "-1,0.5"],
         "current.speed=-1 at {'success.landing_offset_m': 0.0002, 'camera.pixel_noise_px': 0.5}:"),
    ],
)  # fmt: skip
def test_what_cannot_be_searched_is_said_in_one_line(searched_campaign, args, message):
    f = searched_campaign[0]
    r = dockctl("boundary", f, *args)
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.startswith(message) and r.stderr.count("\n") == 1, r.stderr


def test_a_search_that_does_not_settle_stops_at_its_most_runs():
    """Success on both levels, either side of a step, settles neither: each batch asks for a
    value at each level, and the search ends at max_runs, not a batch past it."""

    def on_the_levels(v: float) -> float:
        return 0.9 if v < 0.4 else 0.5

    for max_runs in (125, 131, 500):
        r = searched(on_the_levels, np.random.default_rng(3), max_runs=max_runs)
        assert max_runs - 20 < r["runs"] <= max_runs
