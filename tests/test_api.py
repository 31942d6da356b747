"""The Python API (dockctl.api): the command's numbers and files, raised errors instead of exit
codes, and a documented, keyword-only surface."""

from __future__ import annotations

import inspect
import json
import subprocess
import sys

import numpy as np
import pytest

import dockctl
from dockctl.errors import LogError
from tests.commands import dockctl as command

pytestmark = pytest.mark.slow

SURFACE = {
    "Campaign",
    "Channel",
    "DockctlError",
    "Log",
    "NothingToRunError",
    "RunResult",
    "RunStoppedError",
    "ScenarioError",
    "__version__",
    "compare",
    "examples",
    "load",
    "open",
    "run",
}


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    out = tmp_path_factory.mktemp("api") / "smoke"
    return dockctl.run("example:smoke", output=out, jobs=1, logs="all", report=False)


def test_a_run_through_the_api_writes_the_command_s_cases_byte_for_byte(smoke, tmp_path):
    r = command("run", "example:smoke", "-o", tmp_path / "cli", "-j", 1, "--logs", "all")
    assert r.returncode == 0, r.stderr
    assert (smoke.dir / "cases.parquet").read_bytes() == (
        tmp_path / "cli" / "cases.parquet"
    ).read_bytes()
    assert smoke.exit_code == 0 and not smoke.interrupted
    assert smoke.summary["campaign"]["file"] == "example:smoke"
    assert smoke.summary["aggregate"]["success_rate"] == smoke.success_rate == 1.0


def test_the_cases_are_a_table_with_one_row_a_case(smoke):
    cases = smoke.cases
    assert cases.num_rows == 4
    assert cases["id"].to_pylist()[0] == "c0000_x-0.4_y-0.3"
    assert cases["success"].to_pylist() == [True] * 4
    frame = cases.to_pandas()
    assert list(frame["index"]) == [0, 1, 2, 3]
    assert smoke.failed().num_rows == 0


def test_a_log_s_channel_comes_as_columns_on_its_time_base(smoke):
    log = smoke.log("c0000")
    assert log.path.name == "c0000_x-0.4_y-0.3.mcap"
    assert "/vehicle/state" in log.topics and "/scene" in log.topics
    state = log.channel("/vehicle/state")
    assert state.t[0] == 0.0 and np.all(np.diff(state.t) > 0)
    assert len(state) == len(state["x"]) == len(state.t)
    # the case starts 0.4 m behind and 0.3 m left of the platform and lands on it
    assert state["x"][0] == pytest.approx(-0.4) and state["y"][0] == pytest.approx(-0.3)
    assert abs(state["x"][-1]) < 0.02 and abs(state["y"][-1]) < 0.02
    assert list(state.to_pandas().index[:2]) == [0.0, 0.02]
    assert log.scenario["platform"]["depth_m"] > 0
    with pytest.raises(LogError, match="no field 'nope'"):
        state["nope"]
    with pytest.raises(LogError, match="no plot channel '/nope'"):
        log.channel("/nope")


def test_a_missing_case_or_log_is_a_dockctl_error(smoke, tmp_path):
    with pytest.raises(dockctl.DockctlError, match="no case 'c0099'"):
        smoke.log("c0099")
    quiet = dockctl.run("example:smoke", output=tmp_path / "q", jobs=1, logs="none", report=False)
    with pytest.raises(dockctl.DockctlError, match="has no log"):
        quiet.log("c0001")


def test_failed_cases_and_the_exit_code_of_a_failing_run(tmp_path):
    r = dockctl.run(
        "example:smoke",
        output=tmp_path / "f",
        jobs=1,
        logs="none",
        report=False,
        set=["time_limit_s=5"],
    )
    assert r.exit_code == 1
    assert r.failed().num_rows == 4
    assert set(r.failed()["outcome"].to_pylist()) == {"timeout"}
    assert not all(e["ok"] for e in r.summary["expectations"])


def test_compare_gives_the_command_s_numbers(smoke, tmp_path):
    b = dockctl.run("example:smoke", output=tmp_path / "b", jobs=1, logs="none", report=False)
    doc = dockctl.compare(smoke, b.dir, html=tmp_path / "c.html")
    r = command("compare", smoke.dir, b.dir, "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout) == json.loads(json.dumps(doc))
    assert doc["verdict"] == "no significant difference"
    assert (tmp_path / "c.html").read_text().startswith("<!DOCTYPE html>")
    with pytest.raises(dockctl.DockctlError, match="give DIR_A and DIR_B"):
        dockctl.compare(smoke)


def test_open_reads_a_finished_run_and_refuses_what_is_not_one(smoke, tmp_path):
    again = dockctl.open(smoke.dir / "summary.json")
    assert again.dir == smoke.dir and again.summary == smoke.summary
    with pytest.raises(dockctl.DockctlError, match="no summary.json"):
        dockctl.open(tmp_path)


def test_load_raises_the_located_problems_and_never_exits(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text("name: bad\nbase:\n  current: {speed: -1}\n  tim_limit_s: 3\n")
    with pytest.raises(dockctl.ScenarioError) as exc:
        dockctl.load(f)
    assert exc.value.problems == [
        f"{f}:3:20: base.current.speed: Input should be greater than or equal to 0",
        f"{f}:4:3: base.tim_limit_s: unknown key 'tim_limit_s' (did you mean 'time_limit_s'?)",
    ]
    with pytest.raises(dockctl.ScenarioError, match="did you mean example:smoke"):
        dockctl.load("example:smok")
    c = dockctl.load("example:at_sea", seed=3, only=["c0001", "c0002"])
    assert (c.name, c.model.seed, c.case_count, c.selected) == ("at_sea", 3, 2, [1, 2])


def test_the_examples_are_the_shipped_campaigns():
    listed = dockctl.examples()
    assert "smoke" in listed and "at_sea" in listed
    assert listed["paper_docking"].startswith("Paper sec. 4.2: step 2 alone")


def test_the_surface_is_stable_documented_and_keyword_only():
    assert set(dockctl.__all__) == SURFACE
    for name in ("run", "load", "open", "compare", "examples"):
        f = getattr(dockctl, name)
        doc = inspect.getdoc(f)
        assert "Returns\n-------" in doc, name
        params = list(inspect.signature(f).parameters.values())
        if params:
            assert "Parameters\n----------" in doc, name
        assert all(p.kind is p.KEYWORD_ONLY for p in params[2 if name == "compare" else 1 :])
    assert (dockctl.api.__file__ and "py.typed") and (
        __import__("pathlib").Path(dockctl.__file__).parent / "py.typed"
    ).is_file()


def test_importing_dockctl_loads_nothing_heavy():
    """The command imports the package first, before its signals and thread limits are set."""
    code = "import sys, dockctl; print(sorted(m for m in ('numpy', 'numba', 'pyarrow') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
