"""Sobol indices: Saltelli's design as dockctl draws it and SALib's estimators as dockctl calls
them, on the Ishigami function (known indices) in place of the simulation; the campaign's
checks; a run's summary, terminal and report; monte_carlo.yaml against its failure drivers."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from commands import dockctl, refused, write

from dockctl.campaign import Cases, load
from dockctl.report.sobol import independent, interactions, leading, sobol_indices

pytestmark = pytest.mark.slow  # Saltelli designs of hundreds of cases

PI = math.pi
ISHIGAMI = f"""
name: ishigami
seed: {{seed}}
monte_carlo:
  cases: 1024
  sampler: saltelli
  params:
    start.x: {{{{dist: uniform, low: {-PI!r}, high: {PI!r}}}}}
    start.y: {{{{dist: uniform, low: {-PI!r}, high: {PI!r}}}}}
    current.direction_deg: {{{{dist: uniform, low: {-PI!r}, high: {PI!r}}}}}
"""


class Model(dict):
    """A test model's results, where the cases table would be: its columns by name."""

    def __len__(self) -> int:
        return len(self["index"])


def ishigami_exact(a: float = 7.0, b: float = 0.1) -> tuple[list[float], list[float]]:
    """The Ishigami function's first- and total-order indices (Ishigami and Homma, 1990)."""
    v = a * a / 8 + b * PI**4 / 5 + b * b * PI**8 / 18 + 0.5
    v1, v2, v13 = 0.5 * (1 + b * PI**4 / 5) ** 2, a * a / 8, 8 * b * b * PI**8 / 225
    return [v1 / v, v2 / v, 0.0], [(v1 + v13) / v, v2 / v, v13 / v]


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_the_ishigami_functions_indices_lie_in_their_intervals(tmp_path, seed):
    campaign = load(write(tmp_path, ISHIGAMI.format(seed=seed))).campaign
    mc = campaign.monte_carlo
    d = Cases(campaign).draws
    assert len(d["start.x"]) == mc.draws == 1024 * 5
    x1, x2, x3 = (np.asarray(d[p]) for p in ("start.x", "start.y", "current.direction_deg"))
    y = np.sin(x1) + 7.0 * np.sin(x2) ** 2 + 0.1 * x3**4 * np.sin(x1)
    s = sobol_indices(Model(index=np.arange(len(y)), energy_j=y), mc, ["energy_j"])
    entry = s["metrics"]["energy_j"]
    s1, st = ishigami_exact()
    for r, first, total in zip(entry["params"], s1, st, strict=True):
        assert r["S1_ci95"][0] <= first <= r["S1_ci95"][1], r
        assert r["ST_ci95"][0] <= total <= r["ST_ci95"][1], r
        assert r["S1"] == pytest.approx(first, abs=0.06) and r["ST"] == pytest.approx(
            total, abs=0.06
        )
    assert [r["param"] for r in interactions(entry)] == ["start.x", "current.direction_deg"]
    assert [r["param"] for r in leading(entry, 1)] == ["start.x"]


def test_the_design_has_its_size_and_its_independent_rows(tmp_path):
    f = write(tmp_path, ISHIGAMI.format(seed=1).replace("1024", "16"))
    mc = load(f).campaign.monte_carlo
    assert mc.draws == 16 * 5
    second = load(f, ["monte_carlo.second_order=true"]).campaign.monte_carlo
    assert second.draws == 16 * 8
    rows = independent(Model(index=np.arange(mc.draws)), mc)
    assert np.flatnonzero(rows).tolist()[:4] == [0, 4, 5, 9]
    d = Cases(load(f).campaign).draws
    a, b = np.flatnonzero(rows)[::2], np.flatnonzero(rows)[1::2]
    for k, path in enumerate(mc.params):  # AB_k: A with column k of B
        ab = a + 1 + k
        assert np.array_equal(d[path][ab], d[path][b])
        for other in set(mc.params) - {path}:
            assert np.array_equal(d[other][ab], d[other][a])
    r = dockctl("cases", f)
    assert r.returncode == 0 and len(r.stdout.splitlines()) == 1 + 80


@pytest.mark.parametrize("second_order", [False, True])
def test_the_design_is_salib_s_to_the_bit_drawn_where_a_case_asks(tmp_path, second_order):
    """Issue 45, item 19: the design was SALib's matrix, every case's every draw at once (a
    hundred parameters and half a million cases took 2.9 GB at -j 2); it is now crossed from
    its base samples where a case asks, and each value is SALib's, mapped as before."""
    from SALib.sample import sobol as design

    from dockctl.campaign.draws import _SAMPLER_KEY, drawn_values, taken

    f = write(tmp_path, SALTELLI_KINDS.format(second=str(second_order).lower()))
    campaign = load(f).campaign
    mc = campaign.monte_carlo
    rng = np.random.default_rng(np.random.SeedSequence(campaign.seed, spawn_key=_SAMPLER_KEY))
    cube = {"num_vars": 4, "names": list(mc.params), "bounds": [[0.0, 1.0]] * 4}
    u = design.sample(cube, mc.cases, calc_second_order=second_order, seed=rng)
    cases = Cases(campaign)
    assert len(cases) == len(u) == mc.draws
    rows = cases.batch(list(range(len(cases))))
    for j, (path, dist) in enumerate(mc.params.items()):
        expected = taken(drawn_values(path, dist, u[:, j]), list(range(len(u))))
        assert [c.overrides[path] for c in rows] == expected, path


SALTELLI_KINDS = """
name: kinds
seed: 11
monte_carlo:
  cases: 32
  sampler: saltelli
  second_order: {second}
  params:
    current.speed: {{dist: uniform, low: 0.0, high: 0.5}}
    vehicle.mass_error: {{dist: truncnormal, mean: 0, std: 0.05, low: -0.15, high: 0.15}}
    faults.active: {{dist: choice, values: [none, thruster, usbl], weights: [2, 1, 1]}}
    control.max_attempts: {{dist: uniform, low: 1, high: 3}}
"""


def test_a_design_of_135_parameters_is_drawn_in_bounded_memory():
    """Issue 45, item 19: 561,152 cases of 135 parameters; the matrix alone is 606 MB."""
    import tracemalloc

    from dockctl.campaign.draws import draws
    from dockctl.campaign.models import MonteCarlo
    from dockctl.campaign.paths import SCENARIO_LEAVES

    params = {}
    for path, leaf in [(p, v) for p, v in SCENARIO_LEAVES.items() if v.annotation is float][:135]:
        lo = -1.0 if leaf.bounds[0] is None else leaf.bounds[0]
        hi = lo + 2.0 if leaf.bounds[1] is None else leaf.bounds[1]
        params[path] = {
            "dist": "uniform",
            "low": lo + 0.4 * (hi - lo),
            "high": lo + 0.6 * (hi - lo),
        }
    mc = MonteCarlo(cases=4096, sampler="saltelli", second_order=False, params=params)
    assert mc.draws == 561_152
    tracemalloc.start()
    try:
        d = draws(mc, 7)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert len(d) == 135 and len(next(iter(d.values()))) == 561_152
    assert peak < 100e6, peak


@pytest.mark.parametrize(
    "change, message",
    [
        ("cases: 1024", "monte_carlo.cases: 1000: Saltelli's design takes a power of 2 base "
         "samples (such as 512)"),
        ("sampler: saltelli", "analysis.sobol: Sobol indices need monte_carlo.sampler: saltelli"),
    ],
)  # fmt: skip
def test_what_the_indices_need_is_a_located_error(tmp_path, change, message):
    text = ISHIGAMI.format(seed=1) + "analysis: {sobol: [success]}\n"
    new = {"cases: 1024": "cases: 1000", "sampler: saltelli": "sampler: lhs"}[change]
    f = write(tmp_path, text.replace(change, new))
    assert refused(f).split(": ", 1)[1] == message
    swept = write(tmp_path, text + "sweep: {dt: [0.01, 0.02]}\n", "s.yaml")
    assert refused(swept).endswith(
        "analysis.sobol: Sobol indices are of a campaign without a sweep: draw the swept parameter"
    )


RUN = """
name: small_sobol
seed: 4
base: {steps: docking, start: {x: 0.5, y: 0.5}, current: {speed: 0.0}, time_limit_s: 30}
monte_carlo:
  cases: 16
  sampler: saltelli
  params:
    start.x: {dist: uniform, low: -1.0, high: 1.0}
    camera.pixel_noise_px: {dist: uniform, low: 0.0, high: 2.0}
    success.landing_offset_m: {dist: uniform, low: 0.0001, high: 0.01}
analysis: {sobol: [success, margin, margin.time]}
"""


def test_a_run_has_its_indices_in_the_summary_the_terminal_and_the_report(tmp_path):
    f = write(tmp_path, RUN)
    r = dockctl("run", f, "-o", tmp_path / "r", "-j", "1", "--logs", "none")
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "r" / "summary.json").read_text())["sobol"]
    assert (s["base_samples"], s["cases"]) == (16, 80)
    assert list(s["metrics"]) == ["success", "margin", "margin.time"]
    top = leading(s["metrics"]["margin"], 1)[0]
    assert top["param"] == "success.landing_offset_m"  # the limit the margin is measured to
    lines = [line for line in r.stdout.splitlines() if line.startswith("sobol ")]
    assert lines[1].startswith(f"sobol margin: ST (S1) {top['param']} {top['ST']:.2f} ")
    md = (tmp_path / "r" / "summary.md").read_text()
    assert "## Sobol indices" in md and "### margin.time" in md
    html = (tmp_path / "r" / "report.html").read_text()
    assert 'alt="Sobol indices, S1 and ST"' in html
    assert s["metrics"]["success"].get("params") or s["metrics"]["success"]["why_none"]
    part = dockctl("run", f, "-o", tmp_path / "p", "-j", "1", "--only", "c0000", "-q")
    assert part.returncode == 0
    cut = json.loads((tmp_path / "p" / "summary.json").read_text())["sobol"]
    assert cut == {"base_samples": 16, "cases": 80, "metrics": {}, "missing": 79}


def test_monte_carlo_leads_with_the_parameters_its_drivers_name(tmp_path):
    """The three parameters of the largest total-order index of success on Saltelli's design
    of monte_carlo.yaml are the three leading failure drivers of monte_carlo.yaml itself."""
    mc = "scenarios/monte_carlo.yaml"
    assert dockctl(
        "run", mc, "-o", tmp_path / "d", "-q", "--no-report", "--logs", "none"
    ).returncode in (0, 1)
    sets = ["monte_carlo.sampler=saltelli", "monte_carlo.cases=64", "analysis.sobol=[success]"]
    args = [a for s in sets for a in ("--set", s)]
    r = dockctl("run", mc, "-o", tmp_path / "s", "-q", "--no-report", "--logs", "none", *args)
    assert r.returncode in (0, 1), r.stderr
    drivers = json.loads((tmp_path / "d" / "summary.json").read_text())["aggregate"]["drivers"]
    sobol = json.loads((tmp_path / "s" / "summary.json").read_text())["sobol"]
    by_st = {row["param"] for row in leading(sobol["metrics"]["success"], 3)}
    assert by_st == {d["param"] for d in drivers[:3]}
    assert by_st == {"current.speed", "current.direction_deg", "start.x"}


def test_an_interaction_is_pointed_out_at_5_percent_for_the_family():
    """Half-widths of 0.05 for S1 and ST combine to 0.071 at 95%: an ST - S1 of 0.09 is
    pointed out for one parameter; among 37, the intervals widen to 1 - 5%/37 ones (by
    1.64, to 0.116), and only an ST - S1 of 0.12 is."""

    def entry(n: int, gap: float) -> dict:
        r = {"param": "p", "S1": 0.1, "ST": 0.1 + gap, "interaction": gap}
        r |= {"S1_ci95": [0.05, 0.15], "ST_ci95": [0.05 + gap, 0.15 + gap]}
        others = {"interaction": 0.0, "S1_ci95": [0, 0.1], "ST_ci95": [0, 0.1]}
        return {"params": [r] + [{"param": f"q{k}", **others} for k in range(n - 1)]}

    assert [r["param"] for r in interactions(entry(1, 0.09))] == ["p"]
    assert interactions(entry(37, 0.09)) == []
    assert [r["param"] for r in interactions(entry(37, 0.12))] == ["p"]
