"""The cases table (cases.parquet) and the journal it is merged from: typed columns, rows that
come back as they went in, row groups read one at a time, the same bytes however the run got
there."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq
import pytest
from commands import QUICK, cases, dockctl, write

from dockctl import campaign
from dockctl import runner as runs
from dockctl.report import table as tables
from dockctl.runner import journal
from dockctl.runner.local import Local
from dockctl.sim.core.vehicle import ACTUATORS
from dockctl.sim.row import error_row

SWEPT = """\
name: kinds
seed: 5
base:
  steps: docking
  time_limit_s: 0.3
sweep:
  propulsion.model: [ideal, thrusters]
  camera.pattern.grid: [3, 4]
monte_carlo:
  cases: 2
  params:
    start.y: {dist: uniform, low: -0.2, high: 0.2}
    faults.active: {dist: choice, values: [none, camera]}
"""


def test_columns_are_typed_and_rows_come_back_as_they_went_in(tmp_path):
    f = write(tmp_path, SWEPT)
    assert dockctl("run", f, "-o", tmp_path / "r", "--logs", "none", "--no-report").returncode in (
        0,
        1,
    )
    schema = pq.read_schema(tmp_path / "r" / "cases.parquet")
    kinds = {n: schema.field(n).type for n in schema.names}
    assert kinds["param.propulsion.model"] == kinds["param.faults.active"] == pa.string()
    assert kinds["param.camera.pattern.grid"] == pa.int64()
    assert kinds["param.start.y"] == kinds["thruster_8.peak_command"] == pa.float64()
    assert kinds["seed"] == pa.uint64() and kinds["success"] == pa.bool_()
    rows = cases(tmp_path / "r")
    # the signed reading docs/guide/outputs.md gives: the same 64 bits, seed - 2^64 above 2^63
    seeds = pq.read_table(tmp_path / "r" / "cases.parquet", columns=["seed"])["seed"]
    signed = pc.cast(seeds, "int64", safe=False).to_pylist()
    assert signed == [r["seed"] - (r["seed"] >= 2**63) * 2**64 for r in rows]
    assert [len(r["saturation"]) for r in rows] == [4] * 4 + [8] * 4  # 4 axes, then 4 thrusters
    layout = tables.Table(tmp_path / "r" / "cases.parquet").layout
    error = error_row("c0001_modelideal_grid3", rows[1]["params"], 7, "the case raised X")
    pairs = [(0, rows[0]), (1, error), (5, rows[5])]
    assert layout.rows(layout.batch(pairs)) == pairs


def test_a_table_of_many_row_groups_is_read_and_merged_a_group_at_a_time(tmp_path, monkeypatch):
    """Row groups of 4 rows: the rows at any positions come from their groups; a run stopped
    after some batches and resumed writes the same bytes as one that was not."""
    monkeypatch.setattr(journal, "ROW_GROUP", 4)
    text = QUICK.replace("cases: 3", "cases: 11")  # 22 cases, 11 batches of 2
    f = write(tmp_path, text)
    c = campaign.load(f).campaign
    whole = runs.Run.open(c, f, tmp_path / "whole", runs.Options(logs="none", report=False))
    whole.execute()
    whole.finish()
    t = tables.Table(whole.dir / "cases.parquet")
    assert t.file.num_row_groups == 6 and len(t) == 22
    at = [21, 0, 5, 4, 13]
    assert [i for i, _ in t.rows(at)] == at
    assert [r["id"] for _, r in t.rows(at)] == [cases(whole.dir)[k]["id"] for k in at]
    run = runs.Run.create(c, f, tmp_path / "cut", runs.Options(logs="none", executor=Local(2)))
    run.execute(stop_requests=lambda: run.finished >= 6)  # three batches or so, then a stop
    run.finish(report=False)
    assert run.interrupted and 6 <= len(cases(run.dir)) < 22
    again = runs.Run.resume(c, f, tmp_path / "cut", runs.Options(logs="none", report=False))
    assert sum(map(len, again.pending())) == 22 - len(cases(run.dir))
    again.execute()
    again.finish()
    assert (whole.dir / "cases.parquet").read_bytes() == (run.dir / "cases.parquet").read_bytes()


def test_a_run_keeps_a_few_flags_a_case_and_no_row(tmp_path):
    f = write(tmp_path, QUICK)
    c = campaign.load(f).campaign
    run = runs.Run.create(c, f, tmp_path / "r", runs.Options(logs="none", executor=Local(1)))
    run.execute()
    led = run.ledger
    assert led.done.all() and not led.success.any() and list(led.failed()) == list(range(6))
    assert not hasattr(run, "rows") and led.logs == {}
    parts = sorted((run.dir / "journal").glob("*.parquet"))
    assert len(parts) == 3 and all(len(pq.read_table(p)) == 2 for p in parts)
    run.finish(report=False)
    assert np.array_equal(led.source, np.zeros(6)) and list(led.position) == list(range(6))


@pytest.mark.parametrize("n", [0, 1])
def test_an_empty_or_one_case_table_still_reads(tmp_path, n):
    f = write(tmp_path, QUICK)
    c = campaign.load(f).campaign
    sel = list(range(n))
    run = runs.Run.create(c, f, tmp_path / "r", runs.Options(logs="none", selected=sel or None))
    if n:
        run.execute()
    summary = run.finish(report=False)
    t = tables.Table(run.dir / "cases.parquet")
    assert len(t) == summary["aggregate"]["cases"] == n and t.problem() is None
    assert t.rows(np.arange(n)) == t.rows() and t.sample(10) == [_drawn(r) for _, r in t.rows()]


def _drawn(row: dict) -> dict:
    """What Table.sample gives of a row: the figures' fields of its CaseRow."""
    sat = {a: {"fraction": s["fraction"]} for a, s in row["saturation"].items() if a in ACTUATORS}
    return {k: row[k] for k in tables.DRAWN} | {"params": row["params"], "saturation": sat}


def test_a_sample_draws_the_rows_evenly_with_the_figures_fields(tmp_path):
    f = write(tmp_path, QUICK)
    c = campaign.load(f).campaign
    run = runs.Run.create(c, f, tmp_path / "r", runs.Options(logs="none"))
    run.execute()
    run.finish(report=False)
    t = tables.Table(run.dir / "cases.parquet")
    n = len(t)
    at = np.linspace(0, n - 1, 3).round().astype(int)
    assert n > 3 and t.sample(3) == [_drawn(r) for _, r in t.rows(at)]


def test_a_conversion_leaves_pandas_unloaded_and_importable():
    # pyarrow would import pandas (SALib's) at the first pa.array of every dockctl process
    code = (
        "import sys; import pyarrow as pa; import dockctl.report.table; "
        "pa.array([1.0, None]); pa.array(['a']); print('pandas' in sys.modules); "
        "import pandas; print(pa.table({'a': [1, 2]}).to_pandas().shape)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split("\n")[:2] == ["False", "(2, 1)"]
