"""An unrecorded batch's rows made from the core's records as arrays (run.rows, run.batch)
against the rows made one case at a time (sim.mission.simulate_case, sim.row.case_row,
report.table.Layout.batch): the same bytes. And the cases' seeds made at once
(campaign.seeds) against numpy's SeedSequence."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest

from dockctl.campaign import Cases, case_seed
from dockctl.campaign.load import load
from dockctl.campaign.seeds import spawned_seeds
from dockctl.runner import batch
from dockctl.sim import mission
from dockctl.sim.pack import pack
from dockctl.sim.row import case_row

ROOT = Path(__file__).resolve().parent.parent


def _bytes(b: pa.RecordBatch) -> bytes:
    return b.serialize().to_pybytes()


def _one_at_a_time(plan: batch.Plan, cases: Cases, indices: list[int]) -> pa.RecordBatch:
    specs = [cases[i] for i in indices]
    scenarios = [cases.scenario(c) for c in specs]
    rows = []
    for c, s, k in zip(specs, scenarios, pack(scenarios), strict=True):
        r = mission.simulate_variant(k, c.seed, False, s.control.variant)
        ctl = batch.controller_of(s.control.variant)
        rows.append((c.index, case_row(c.id, cases.params(c, s), c.seed, r, None, ctl)))
    return plan.table.batch(rows)


def _batched(plan: batch.Plan, indices: list[int]) -> batch.Done:
    return batch.run_batch(batch.Worker.of(plan), indices)


# campaigns whose cases end in most outcomes, with and without thrusters, noise and the
# navigation filter, and a plugin's, with the outcomes each gives
CAMPAIGNS = {
    "smoke": ("smoke.yaml", [], {"docked"}),
    "monte_carlo": (
        "monte_carlo.yaml",
        ["monte_carlo.cases=40"],
        {"docked", "tilted_landing", "tumbled"},
    ),
    "rough_sea": ("rough_sea.yaml", ["monte_carlo.cases=8"], {"docked"}),
    "controllers": ("controllers.yaml", ["monte_carlo.cases=4"], {"docked", "timeout"}),
}
STEP_2 = """
name: {name}
base:
  steps: docking
  time_limit_s: 40
  start: {{x: 0.3, y: 0.2}}
  propulsion: {{model: thrusters}}
sweep:
  docking.w_0: [0.1, 0.5]
  start.y: [0.2, {far}]
  {limit}
  docking.k_ev: [0.5, {k_ev}]
"""
CRAFTED = {  # step-2 missions that land hard, tilted, off the platform, or lose it
    "landings": (
        {"far": 1.5, "limit": "success.tilt_rad: [0.35, 0.01]", "k_ev": 40.0},
        {"docked", "hard_landing", "tilted_landing", "tumbled"},
    ),
    "misses": (
        {"far": 4.0, "limit": "success.landing_offset_m: [0.5, 0.01]", "k_ev": 100.0},
        {"docked", "hard_landing", "missed_platform", "target_lost"},
    ),
}


def _same_rows(campaign) -> set[str]:
    """Whether the batch's bytes are those of its cases one at a time; its outcomes."""
    plan = batch.Plan(campaign, "none", None)
    cases = Cases(campaign)
    indices = list(range(len(cases)))
    got = _batched(plan, indices).rows
    assert got.num_rows == len(indices)
    assert _bytes(got) == _bytes(_one_at_a_time(plan, cases, indices))
    return set(got.column("outcome").to_pylist())


@pytest.mark.slow
@pytest.mark.parametrize("name", CAMPAIGNS)
def test_a_batch_gives_the_bytes_of_its_cases_one_at_a_time(name):
    file, changes, outcomes = CAMPAIGNS[name]
    assert _same_rows(load(ROOT / "scenarios" / file, changes).campaign) >= outcomes


@pytest.mark.parametrize("name", CRAFTED)
def test_a_batch_of_every_landing_gives_the_bytes_of_its_cases(name, tmp_path):
    fields, outcomes = CRAFTED[name]
    path = tmp_path / f"{name}.yaml"
    path.write_text(STEP_2.format(name=name, **fields))
    assert _same_rows(load(path).campaign) == outcomes


def test_a_case_that_raises_is_an_error_row_and_its_batch_goes_on(monkeypatch):
    campaign = load(ROOT / "scenarios" / "smoke.yaml").campaign
    plan = batch.Plan(campaign, "none", None)
    flown = mission.fly_variant

    def fly(cs, ss, sigs, seed, variant, plan):
        if seed == Cases(campaign).seed(1):
            raise ZeroDivisionError("a stand-in for a case that fails")
        flown(cs, ss, sigs, seed, variant, plan)

    monkeypatch.setattr(mission, "fly_variant", fly)
    rows = plan.table.rows(_batched(plan, [0, 1, 2]).rows)
    assert [r["outcome"] for _, r in rows] == ["docked", "error", "docked"]
    assert (
        rows[1][1]["error"] == "the case raised ZeroDivisionError: a stand-in for a case that fails"
    )
    assert rows[1][1]["success"] is False and rows[1][1]["end_time_s"] is None
    assert rows[1][1]["saturation"]["tau_u"]["fraction"] is None


@pytest.mark.parametrize("seed", [0, 1, 2024, 2**32 - 1, 2**32, 2**63 - 1, 2**64 + 5])
def test_seeds_made_at_once_are_numpys(seed):
    rng = np.random.default_rng(seed % 2**32)
    indices = np.array([0, 1, 2, 999, 2**31, 2**32 - 1, *rng.integers(0, 10**7, 40)])
    want = [case_seed(seed, int(i)) for i in indices]
    assert spawned_seeds(seed, indices).tolist() == want


def test_a_campaigns_seeds_made_at_once_are_each_cases():
    campaign = load(ROOT / "scenarios" / "controllers.yaml").campaign  # common random numbers
    cases = Cases(campaign)
    at = [0, 1, 299, 300, 301, len(cases) - 1]
    assert cases.seeds(at).tolist() == [cases.seed(i) for i in at]
    assert cases.seeds([0])[0] == cases.seeds([300])[0]  # the same draw, the same noise
    given = campaign.model_copy(update={"case_seeds": list(range(7, 7 + len(cases)))})
    assert Cases(given).seeds(at).tolist() == [7 + i for i in at]
