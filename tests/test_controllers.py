"""Controller plugins (docs/controllers.md): the example package installed with pip into a
fresh directory, found by its entry points, run in campaigns, compiled and plain Python
giving the same numbers; plugins that read what they are not given, return the wrong shape
or raise, refused before any case runs; one that fails inside a case, an error row."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from commands import cases, dockctl, write

from dockctl.campaign import controllers
from dockctl.campaign.scenario import Scenario
from dockctl.sim import plugins

pytestmark = pytest.mark.process  # the example plugin installed and run in processes

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "dockctl-los-pid"

HOSTILE = ROOT / "tests" / "hostile" / "bad_plugins"  # plugins that must be refused, or
# that do what a plugin must not be able to do to a run (tests/hostile/README.md)
BAD = sorted(p.stem for p in HOSTILE.glob("*.py"))


def _bad_package(root: Path) -> None:
    """A distribution of the bad plugins, installed as pip would lay it out (a package and
    its dist-info with the entry points)."""
    pkg = root / "bad_plugins"
    shutil.copytree(HOSTILE, pkg, ignore=shutil.ignore_patterns("__pycache__"))
    decl = ["from dockctl.controller import Controller"]
    for name in BAD:
        decl.append(f'{name.upper()} = Controller("{name}", hooks="bad_plugins.{name}:Hooks")')
    (pkg / "__init__.py").write_text("\n".join(decl) + "\n")
    info = root / "bad_plugins-0.2.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: bad-plugins\nVersion: 0.2\n")
    eps = [f"{n} = bad_plugins:{n.upper()}" for n in BAD]
    (info / "entry_points.txt").write_text("[dockctl.controllers]\n" + "\n".join(eps) + "\n")


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """The example package pip-installed into a fresh directory, and the bad plugins beside
    it, on this process's path while the module's tests run. It is built from a copy: a
    build in the source tree leaves its build/ there, which an interrupted one leaves broken."""
    root = tmp_path_factory.mktemp("site")
    source = tmp_path_factory.mktemp("example") / EXAMPLE.name
    shutil.copytree(EXAMPLE, source, ignore=shutil.ignore_patterns("build", "*.egg-info"))
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", root, source],
        check=True,
        capture_output=True,
        timeout=600,
    )
    _bad_package(root)
    sys.path.insert(0, str(root))
    controllers.controllers.cache_clear()
    plugins.load.cache_clear()
    yield root
    sys.path.remove(str(root))
    for name in [m for m in sys.modules if m.split(".")[0] in ("dockctl_los_pid", "bad_plugins")]:
        del sys.modules[name]
    controllers.controllers.cache_clear()
    plugins.load.cache_clear()


@pytest.mark.slow
def test_the_installed_example_is_listed_with_its_package_version_and_parameters(installed):
    r = dockctl("controllers", "--json")
    assert r.returncode == 0, r.stderr
    rows = {c["name"]: c for c in json.loads(r.stdout)["controllers"]}
    assert list(rows)[:2] == ["paper", "robust"]
    los = rows["los_pid"]
    assert (los["package"], los["version"], los["state_size"]) == ("dockctl-los-pid", "0.1.0", 2)
    assert los["params"]["k_x"] == 0.25 and len(los["params"]) == 19
    assert rows["los_pid_py"]["hooks"] == "dockctl_los_pid.twin:LosPid"
    text = dockctl("controllers").stdout.splitlines()
    assert text[0].split()[:3] == ["paper", "dockctl", rows["paper"]["version"]]
    assert any(line.split()[:3] == ["los_pid", "dockctl-los-pid", "0.1.0"] for line in text)


@pytest.mark.parametrize("name", ["los_pid", "los_pid_py"])
def test_the_example_passes_check_controller(installed, name):
    r = dockctl("check-controller", name, "--json")
    assert r.returncode == 0, r.stdout + r.stderr
    doc = json.loads(r.stdout)
    checks = {c["check"]: c for c in doc["checks"]}
    assert doc["ok"] and all(c["ok"] for c in doc["checks"])
    assert list(checks) == [
        "declaration", "hooks", "no truth", "step1", "step2", "switch", "abort",
        "determinism", "smoke", "time per step",
    ]  # fmt: skip
    assert checks["smoke"]["said"].startswith("4 of 4 smoke cases docked")
    kind = "plain Python" if name.endswith("_py") else "compiled (numba cfuncs)"
    assert checks["hooks"]["said"].endswith(kind)


CAMPAIGN = """
    name: twins
    seed: 5
    common_random_numbers: true
    base:
      time_limit_s: 120
      camera: {pixel_noise_px: 0.5}
      noise: {position_m: 0.01}
      control:
        params:
          los_pid: {k_x: 0.3}
          los_pid_py: {k_x: 0.3}
    sweep:
      control.variant: [los_pid, los_pid_py]
    monte_carlo:
      cases: 3
      params:
        current.speed: {dist: uniform, low: 0.0, high: 0.3}
        start.y: {dist: uniform, low: -3, high: 3}
"""


def test_the_plain_python_twin_flies_the_compiled_controller_s_numbers(installed, tmp_path):
    f = write(tmp_path, CAMPAIGN)
    r = dockctl("run", f, "-o", tmp_path / "run", "--logs", "all", "-j", 1, "-q", "--no-report")
    assert r.returncode in (0, 1), r.stderr
    rows = cases(tmp_path / "run")
    compiled, python = rows[:3], rows[3:]
    assert all(row["outcome"] != "error" for row in rows)
    assert {row["controller"] for row in compiled} == {"los_pid (dockctl-los-pid 0.1.0)"}
    assert {row["controller"] for row in python} == {"los_pid_py (dockctl-los-pid 0.1.0)"}
    assert sum(row["success"] for row in compiled) >= 2  # it docks, in a current
    numbers = ("end_time_s", "time_to_dock_s", "landing_offset_m", "energy_j", "margin")
    for a, b in zip(compiled, python, strict=True):
        assert a["outcome"] == b["outcome"]
        for key in numbers:
            if a[key] is not None:
                assert b[key] == pytest.approx(a[key], rel=1e-9, abs=1e-12), key
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert s["campaign"]["controllers"] == {
        "los_pid": "dockctl-los-pid 0.1.0",
        "los_pid_py": "dockctl-los-pid 0.1.0",
    }
    md = (tmp_path / "run" / "summary.md").read_text()
    assert "Controllers: los_pid (dockctl-los-pid 0.1.0), los_pid_py (dockctl-los-pid 0.1.0)." in md
    info = json.loads(dockctl("inspect", tmp_path / "run" / rows[0]["log"], "--json").stdout)
    assert info["metadata"]["controller"] == {"name": "los_pid", "package": "dockctl-los-pid 0.1.0"}


@pytest.mark.parametrize(
    ("name", "said"),
    [
        ("reads_truth", "bad_plugins/reads_truth.py:5: dockctl.sim: a controller is given its arrays only"),
        ("wrong_shape", "step1: ValueError: returned shape (3,), not (4,) (tau_u, tau_w, tau_p, tau_r)"),
        ("raises", "step1: ZeroDivisionError: float division by zero"),
        ("wrong_reason", "abort: returned 7"),
    ],
)  # fmt: skip
def test_run_refuses_a_plugin_that_does_not_conform_before_any_case(
    installed, tmp_path, name, said
):
    f = write(tmp_path, f"name: bad\nbase:\n  control: {{variant: {name}}}\n")
    out = tmp_path / "run"
    r = dockctl("run", f, "-o", out, "--logs", "none", "-j", 1)
    assert r.returncode == 2 and r.stdout == ""
    [line] = r.stderr.strip().splitlines()
    assert line.startswith(f"{f}:3:") and f"base.control.variant: controller '{name}': " in line
    assert said in line
    assert not out.exists()  # nothing written
    check = dockctl("check-controller", name)
    assert check.returncode == 1 and f"{name}: does not conform" in check.stdout
    assert said in check.stdout


def test_a_plugin_that_fails_inside_a_case_makes_that_case_an_error_row(installed, tmp_path):
    text = "name: later\nbase: {time_limit_s: 5}\nsweep:\n  control.variant: [paper, fails_later]\n"
    out = tmp_path / "run"
    r = dockctl("run", write(tmp_path, text), "-o", out, "--logs", "none", "-j", 1, "-q")
    assert r.returncode != 2, r.stderr
    paper, failing = cases(out)
    assert paper["outcome"] == "timeout"  # 5 s: no time to dock, but no error
    assert failing["outcome"] == "error"
    assert "the controller's step-1 law returned -1 at t = 1.01 s" in failing["error"]
    assert "RuntimeError: the estimator diverged" in failing["error"]


def test_a_demand_that_is_not_a_number_is_the_controller_s_error_not_the_vehicle_s(
    installed, tmp_path
):
    """Issue 45, item 7: a NaN demand was recorded as the vehicle diverging."""
    text = "name: nan\nbase: {time_limit_s: 5, control: {variant: not_finite}}\n"
    out = tmp_path / "run"
    r = dockctl("run", write(tmp_path, text), "-o", out, "--logs", "none", "-j", 1, "-q")
    assert r.returncode == 3, r.stderr
    [row] = cases(out)
    assert row["outcome"] == "error"
    assert row["error"].endswith(
        "PluginError: the controller's step-1 law returned a demand that is not a finite "
        "number at t = 1.01 s"
    )


SEARCHED = """\
name: searched
base: {time_limit_s: 5, control: {variant: VARIANT}}
monte_carlo:
  cases: 20
  params:
    current.speed: {dist: uniform, low: 0.0, high: 0.5}
"""


@pytest.mark.parametrize("jobs", [1, 2])
@pytest.mark.parametrize("command", ["estimate", "boundary"])
def test_a_search_whose_controller_raises_stops_with_its_error(installed, tmp_path, command, jobs):
    """Issue 45, item 10: at -j 2 the error could not be unpickled and the search hung; at
    -j 1 it was an internal error."""
    f = write(tmp_path, SEARCHED.replace("VARIANT", "fails_later"))
    args = (
        ("--samples", 20)
        if command == "estimate"
        else ("--axis", "current.speed", "--range", "0,0.5")
    )
    r = dockctl(command, f, *args, "-j", jobs)
    assert r.returncode == 3 and r.stdout == "", r.stdout + r.stderr
    assert re.fullmatch(
        r"a run \(seed \d+\) ended in error: PluginError: the controller's step-1 law "
        r"returned -1 at t = 1.01 s: RuntimeError: the estimator diverged\n",
        r.stderr,
    ), r.stderr


def test_a_search_whose_worker_dies_stops_and_says_so(installed, tmp_path):
    """Issue 45, item 10: the pool started another worker and waited for the lost runs."""
    f = write(tmp_path, SEARCHED.replace("VARIANT", "dies"))
    r = dockctl("estimate", f, "--samples", 20, "-j", 2)
    assert r.returncode == 3, r.stdout + r.stderr
    assert r.stderr == (
        "a worker process died (killed, or its controller crashed it): the search stops\n"
    )


def test_a_slow_controller_gives_the_same_cases_at_any_jobs(installed, tmp_path, monkeypatch):
    """Issue 45, item 8: a batch's deadline did not count a plugin's time a step, so that a
    correct but slow controller's batches were killed at -j 2 (their cases errors) and ran at
    -j 1. Here the deadline is cut to 0.5 s a batch of two 3 s cases (1.2 s of sleeping)."""
    from dockctl.runner import local

    monkeypatch.setattr(local, "DEADLINE_S", 0.5)
    monkeypatch.setattr(local, "S_PER_STEP", 0.0)
    text = "name: slow\nbatch_size: 2\nbase: {time_limit_s: 3, control: {variant: slow}}\n"
    text += "sweep: {current.speed: [0.1, 0.2, 0.3, 0.4]}\n"
    f = write(tmp_path, text)
    runs = {}
    for jobs in (1, 2):
        out = tmp_path / f"j{jobs}"
        r = dockctl("run", f, "-o", out, "--logs", "none", "--no-report", "-j", jobs, "-q")
        assert r.returncode == 0, r.stderr
        runs[jobs] = cases(out)
    assert [row["outcome"] for row in runs[2]] == ["timeout"] * 4
    assert runs[1] == runs[2]


def test_a_ctrl_c_in_a_plain_python_law_is_an_interruption_not_the_case_s_error(
    installed, tmp_path, monkeypatch
):
    """Issue 45, item 6: in this process (the API's simulate, check-controller's smoke cases,
    and a run's cases at -j 1 until they moved to a worker) the KeyboardInterrupt was
    swallowed by the ctypes callback and the case recorded for good as the controller's
    error, with a garbage status."""
    from dockctl.sim.mission import simulate

    flag = tmp_path / "ctrl-c"
    monkeypatch.setenv("DOCKCTL_TEST_CTRL_C", str(flag))
    flag.touch()
    s = Scenario(time_limit_s=3.0, control={"variant": "interrupted"})
    with pytest.raises(KeyboardInterrupt):
        simulate([s], [1])
    assert not flag.exists()
    [r] = simulate([s], [1])  # and the next case is none the worse for it
    assert r.outcome == "timeout"


def test_a_plugin_s_cases_at_one_job_run_in_a_worker_that_a_crash_cannot_take_dockctl_with(
    installed, tmp_path
):
    """Issue 45, item 9: at -j 1 the cases ran in dockctl's process, which a hook that kills
    its process (as a crash in compiled code would) took with it, exit 137 and no summary."""
    f = write(tmp_path, "name: dies\nbase: {time_limit_s: 3, control: {variant: dies}}\n")
    out = tmp_path / "run"
    r = dockctl("run", f, "-o", out, "--logs", "none", "--no-report", "-j", 1, "-q")
    assert r.returncode == 3, r.stderr
    [row] = cases(out)
    assert row["outcome"] == "error" and "worker" in row["error"], row["error"]


@pytest.mark.parametrize(
    "name, said",
    [
        ("loops_at_probe", "its hooks did not return within 2 s on the probe (a loop?)"),
        ("crashes_at_probe", "its hooks ended the probe's process (signal SIGSEGV): a crash in a hook?"),
    ],
)  # fmt: skip
def test_a_hook_that_loops_or_crashes_at_the_probe_is_refused_not_a_hang(
    installed, tmp_path, monkeypatch, name, said
):
    """Issue 45, item 9: the probe ran in dockctl's process, which the loop hung (a compiled
    one ignores Ctrl-C and SIGTERM) and the crash killed with no message."""
    from dockctl.runner import conformance

    monkeypatch.setattr(conformance, "PROBE_S", 2.0)
    f = write(tmp_path, f"name: probe\nbase:\n  control: {{variant: {name}}}\n")
    out = tmp_path / "run"
    r = dockctl("run", f, "-o", out, "--logs", "none", "-j", 1)
    assert r.returncode == 2 and r.stdout == "", r.stdout + r.stderr
    assert r.stderr == f"{f}:3:22: base.control.variant: controller '{name}': {said}\n"
    assert not out.exists()
    check = dockctl("check-controller", name)
    assert check.returncode == 1 and said in check.stdout


def test_a_hook_that_reads_past_its_arrays_reaches_nothing_of_the_loop(installed, monkeypatch):
    """Issue 45, item 11: the hooks were given views of the loop's records, and a plugin that
    passes check-controller read the true state past its own with as_strided."""
    from dockctl.sim.core.layout import STATE
    from dockctl.sim.mission import simulate

    at = (STATE.fields["x"][1] - STATE.fields["ctl_x"][1]) // 8  # the true north position
    monkeypatch.setenv("DOCKCTL_TEST_TRUTH_AT", str(at))
    s = Scenario(time_limit_s=0.5, record_rate_hz=100.0, control={"variant": "reads_past"})
    [r] = simulate([s], [1], record=True)
    T = r.trajectory
    assert abs(T["x"][0]) > 1.0  # the start, metres from the DP point
    assert not np.any(np.isclose(T["tau_r_cmd"][:10], T["x"][:10], rtol=0, atol=1e-6))


def test_a_variant_or_parameters_no_controller_takes_are_located_errors(installed, tmp_path):
    f = write(
        tmp_path,
        """
        name: wrong
        base:
          control:
            variant: nope
            params:
              los_pid: {k_x: -1.0, lookahead: 3.0}
        """,
    )
    r = dockctl("validate", f)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert (
        lines[0].startswith(f"{f}:5:")
        and "base.control.variant: Value error, no controller 'nope'" in lines[0]
    )
    assert any(
        ":7:" in x and "base.control.params.los_pid.k_x: Input should be greater than 0" in x
        for x in lines
    )
    assert any("base.control.params.los_pid.lookahead: unknown key 'lookahead'" in x for x in lines)


def test_the_installed_controllers_are_in_the_json_schema(installed):
    r = dockctl("schema")
    doc = json.loads(r.stdout)
    control = doc["$defs"]["Control"]["properties"]
    assert (
        control["variant"]["enum"][:2] == ["paper", "robust"]
        and "los_pid" in control["variant"]["enum"]
    )
    assert control["params"]["properties"]["los_pid"]["properties"]["k_x"]["default"] == 0.25


@pytest.mark.slow
def test_the_example_package_s_own_tests_pass(installed):
    r = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", EXAMPLE / "tests"],
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, "PYTHONPATH": str(installed)},
        cwd=installed,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert " passed" in r.stdout


def test_docs_list_every_observation_and_nominal_value_at_its_index():
    from dockctl.sim.core.hooks import NOMINAL, OBS

    text = (ROOT / "docs" / "controllers.md").read_text()
    for table in (OBS, NOMINAL):
        for i, (name, unit, meaning) in enumerate(table):
            assert f"| {i} | `{name}` | {unit or '-'} | {meaning} |" in text, name


def test_the_built_in_controllers_are_plugins_declared_and_checked_like_any_other():
    """paper and robust: dockctl's own entry points, hooks of the interface that pass the
    conformance check (the goldens, tests/test_golden.py, are their numbers unchanged)."""
    from importlib import metadata

    own = {
        ep.name: ep.value
        for ep in metadata.entry_points(group=controllers.GROUP)
        if ep.dist and ep.dist.name == "dockctl"
    }
    assert own == {
        "paper": "dockctl.campaign.controllers:PAPER",
        "robust": "dockctl.campaign.controllers:ROBUST",
    }
    assert controllers.get("robust").hooks == "dockctl.sim.core.builtin:ROBUST"
    r = dockctl("check-controller", "robust")
    assert r.returncode == 0, r.stdout
    lines = r.stdout.splitlines()
    assert lines[1] == "ok   hooks: dockctl.sim.core.builtin:ROBUST: compiled (numba cfuncs)"
    assert lines[-1] == "robust: conforms"


def test_the_built_in_declarations_name_the_core_s_state():
    """campaign.controllers declares the built-ins' state size and kept channels without the
    core; they are the offsets of sim.core.builtin_layout's BUILTIN_STATE."""
    from dockctl.sim.core import builtin

    for c in (controllers.PAPER, controllers.ROBUST):
        assert (dict(c.channels), c.state_size) == (builtin.CHANNELS, builtin.STATE_SIZE)


def test_every_abort_code_has_the_reason_a_log_gives():
    """A descent abandoned by a plugin's abort rule (code 4) is said as such in the /events
    channel, as R11's three reasons are, not as "unknown"."""
    from dockctl.limits import ABORT_REASONS, Abort

    assert set(ABORT_REASONS) == {a for a in Abort if a}
    assert ABORT_REASONS[Abort.PLUGIN] == "the controller's abort rule"
