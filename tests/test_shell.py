"""The shell around the core: validation as strict as the JSON Schema, the usual file modes,
output that reads well off a terminal, messages that say what they mean."""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys

import pytest
import yaml
from commands import QUICK, cases, dockctl, refused, write

from dockctl.report.summary import check_expectations

pytestmark = pytest.mark.process  # worker pools, signals and dockctl processes


def test_a_field_both_swept_and_drawn_is_a_located_error(tmp_path):
    f = write(
        tmp_path,
        """\
name: both
sweep:
  start.x: [-8, -6]
monte_carlo:
  cases: 2
  params:
    start.x: {dist: uniform, low: -9, high: -5}
""",
    )
    assert refused(f) == (
        f"{f}:7:5: monte_carlo.params.start.x: swept and drawn: a field takes its values "
        "from sweep or from monte_carlo"
    )


def test_a_string_is_not_a_number_nor_a_boolean(tmp_path):
    f = write(
        tmp_path,
        """\
name: quoted
seed: "5"
base:
  start: {x: "1.5"}
  camera: {enabled: "off"}
  predock: {adaptation: [1, 2, 3, 4, 5, 6]}
""",
    )
    r = dockctl("validate", f)
    assert r.returncode == 2
    assert r.stderr.splitlines() == [
        f"{f}:2:7: seed: Input should be a valid integer",
        f"{f}:4:14: base.start.x: Input should be a valid number",
        f"{f}:5:21: base.camera.enabled: Input should be a valid boolean",
    ]


def test_run_files_get_the_usual_mode(tmp_path):
    old = os.umask(0o022)
    try:
        out = tmp_path / "run"
        assert (
            dockctl(
                "run", "--no-report", write(tmp_path, QUICK), "-o", out, "--logs", "all"
            ).returncode
            == 0
        )
    finally:
        os.umask(old)
    for name in ("campaign.yaml", "run.json", "cases.parquet", "summary.json", "summary.md"):
        assert stat.S_IMODE((out / name).stat().st_mode) == 0o644, name
    for log in (out / "logs").iterdir():
        assert stat.S_IMODE(log.stat().st_mode) == 0o644


def test_off_a_terminal_the_case_table_is_plain_and_whole(tmp_path):
    text = QUICK.replace("name: quick", "name: a_rather_long_campaign_name_for_the_table")
    r = dockctl(
        "run", "--no-report", write(tmp_path, text), "-o", tmp_path / "run", "--logs", "none"
    )
    lines = r.stdout.splitlines()
    assert lines[0] == "a_rather_long_campaign_name_for_the_table"
    assert lines[1].split() == ["case", "outcome", "dock", "[s]", "switch", "[s]"] + [
        "offset",
        "[m]",
        "speed",
        "[m/s]",
    ]
    assert lines[2].startswith("c0000_x-0.3  timeout") and "…" not in r.stdout
    assert all("│" not in line and "┃" not in line for line in lines)


def test_an_expectation_says_ok_once_and_names_what_is_missing():
    from dockctl.campaign import Expect

    agg = {"cases": 0, "success_rate": None, "time_to_dock_s": {"p90": None}}
    e = Expect(max_p90_time_to_dock_s=10)
    [x] = check_expectations(e, agg)
    assert x["reason"] == "p90_time_to_dock_s: no value to compare (no case finished)"
    agg = {"cases": 3, "success_rate": 1.0}
    [x] = check_expectations(Expect(min_success_rate=1.0), agg)
    assert x["ok"] and x["reason"] == "success_rate = 1, at least 1"


def test_report_prints_without_touching_the_run(tmp_path):
    out = tmp_path / "run"
    assert dockctl("run", write(tmp_path, QUICK), "-o", out, "--logs", "none").returncode == 0
    before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    r = dockctl("report", out / "summary.json")
    assert r.returncode == 0 and "0/6 succeeded" in r.stdout
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == before
    assert json.loads((out / "summary.json").read_text())["campaign"]["name"] == "quick"


def test_the_wilson_interval_is_scipys():
    """The summary's interval is the Wilson score interval; it is written out by hand so that
    writing a summary does not import scipy.stats (half a second), and checked here."""
    from scipy.stats import binomtest

    from dockctl.report.metrics import wilson_interval

    for n in (1, 2, 7, 18, 100, 1000):
        for k in sorted({0, 1, n // 3, n // 2, n - 1, n}):
            ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
            lo, hi = wilson_interval(k, n)
            assert abs(lo - ci.low) < 1e-12 and abs(hi - ci.high) < 1e-12, (k, n)


def test_version():
    from dockctl import __version__

    r = dockctl("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"dockctl {__version__}"


def test_shell_completion_is_offered():
    r = dockctl("--help")
    assert "--install-completion" in r.stdout and "--show-completion" in r.stdout


def test_junit_has_a_test_per_case_and_per_expectation(tmp_path):
    from xml.etree import ElementTree as ET

    text = QUICK + "expect:\n  min_success_rate: 0.5\n  max_outcome_count: {timeout: 6}\n"
    junit = tmp_path / "junit.xml"
    r = dockctl(
        "run",
        "--no-report",
        write(tmp_path, text),
        "-o",
        tmp_path / "run",
        "--logs",
        "none",
        "--junit",
        junit,
    )
    assert r.returncode == 1  # every case times out in 1 s: success rate 0
    root = ET.parse(junit).getroot()
    cases, expectations = root.findall("testsuite")
    assert (cases.get("tests"), cases.get("failures")) == ("6", "6")
    first = cases.find("testcase")
    assert first.get("name") == "c0000_x-0.3"
    assert first.find("failure").get("message") == "timeout: time limit reached at 1.00 s"
    assert (expectations.get("tests"), expectations.get("failures")) == ("2", "1")
    messages = [f.get("message") for f in expectations.iter("failure")]
    assert messages == ["success_rate = 0 should be at least 0.5 (off by 0.5)"]


def test_json_output_of_validate_cases_and_inspect(tmp_path):
    good = write(tmp_path, QUICK)
    bad = write(tmp_path, 'name: q\nseed: "5"\n', "bad.yaml")
    r = dockctl("validate", good, bad, "--json")
    assert r.returncode == 2 and r.stderr == ""
    assert json.loads(r.stdout) == {
        "files": [
            {"file": str(good), "ok": True, "cases": 6, "problems": []},
            {
                "file": str(bad),
                "ok": False,
                "cases": None,
                "problems": [f"{bad}:2:7: seed: Input should be a valid integer"],
            },
        ]
    }
    r = dockctl("cases", good, "--json")
    doc = json.loads(r.stdout)
    assert r.returncode == 0 and doc["paths"] == ["start.x", "start.y"]
    assert len(doc["cases"]) == 6 and doc["cases"][0]["values"]["start.x"] == -0.3
    out = tmp_path / "run"
    assert dockctl("run", "--no-report", good, "-o", out).returncode == 0
    log = next((out / "logs").iterdir())
    r = dockctl("inspect", log, "--json", "--extract-scenario", tmp_path / "one.yaml")
    doc = json.loads(r.stdout)  # one document, nothing else
    assert doc["attachments"] == ["scenario.yaml"] and doc["messages"] > 100
    assert {c["topic"] for c in doc["channels"]} >= {"/tf", "/scene", "/events"}
    assert (tmp_path / "one.yaml").exists()


def test_logs_choices_are_completed_by_the_shell():
    env = {**os.environ, "_DOCKCTL_COMPLETE": "complete_bash"}
    env.update(COMP_WORDS="dockctl run --logs ", COMP_CWORD="3")
    r = subprocess.run(
        [sys.executable, "-m", "dockctl"], env=env, capture_output=True, text=True, timeout=60
    )
    assert r.returncode == 0 and r.stdout.split() == ["all", "failures", "none"]


def test_help_is_plain_and_shows_the_choices():
    r = dockctl("run", "--help")
    assert r.returncode == 0
    assert r.stdout.startswith("Usage: dockctl run [OPTIONS] [FILE]...\n")
    assert "--logs <all|failures|none>" in r.stdout
    for command in ("run", "validate", "cases", "inspect", "report", "schema"):
        text = dockctl(command, "--help").stdout
        for noise in ("<bool>", "{", "<path>", "<list", "<str>", "│", "9223372036854775807"):
            assert noise not in text, (command, noise)
    assert "Usage: dockctl inspect [OPTIONS] LOG.mcap" in dockctl("inspect", "--help").stdout


MIXED = """\
name: mixed
seed: 3
base:
  steps: docking
  time_limit_s: 18.5
sweep:
  start.x: [-0.4, 2.5]
"""


def test_set_overrides_a_field_and_its_mistakes_are_located(tmp_path):
    f = write(tmp_path, MIXED)
    out = tmp_path / "run"
    r = dockctl(
        "run", "--no-report", f, "-o", out, "-q", "--set", "current.speed=0.1", "--set", "seed=9"
    )
    assert r.returncode == 0 and r.stdout == ""
    resolved = yaml.safe_load((out / "campaign.yaml").read_text())
    assert resolved["base"]["current"]["speed"] == 0.1 and resolved["seed"] == 9
    args = ["--set", "curent.speed=1", "--set", "start.x=abc", "--set", "seed=-1"]
    args += ["--set", "expect.min_sucess_rate=1", "--set", "oops"]
    r = dockctl("run", "--no-report", f, "-o", tmp_path / "bad", *args)
    assert r.returncode == 2 and r.stdout == "" and not (tmp_path / "bad").exists()
    assert sorted(r.stderr.splitlines()) == [
        "--set curent.speed=1: unknown scenario field (did you mean 'current.speed'?)",
        "--set expect.min_sucess_rate=1: expect.min_sucess_rate: unknown key "
        "'min_sucess_rate' (did you mean 'min_success_rate'?)",
        "--set oops: expected PATH=VALUE, e.g. current.speed=0.3",
        "--set seed=-1: seed: Input should be greater than or equal to 0",
        "--set start.x=abc: base.start.x: Input should be a valid number",
    ]


def test_only_and_failed_from_rerun_cases_with_their_seeds(tmp_path):
    f = write(tmp_path, MIXED)
    first = tmp_path / "first"
    assert dockctl("run", "--no-report", f, "-o", first, "--logs", "none", "-q").returncode == 0
    rows = cases(first)
    assert [r["outcome"] for r in rows] == ["docked", "timeout"]
    again = tmp_path / "again"
    r = dockctl("run", "--no-report", "--failed-from", first, "-o", again, "--logs", "none")
    assert r.returncode == 0, r.stderr
    assert cases(again) == rows[1:]
    r = dockctl(
        "run", "--no-report", f, "--only", "c0000", "-o", tmp_path / "one", "--logs", "none"
    )
    assert r.returncode == 0
    assert cases(tmp_path / "one") == rows[:1]
    r = dockctl("run", "--no-report", f, "--only", "c0002", "-o", tmp_path / "none")
    assert r.returncode == 2
    assert (
        r.stderr.strip()
        == "--only c0002: no such case in mixed (ids c0000 to c0001, see dockctl cases)"
    )
    r = dockctl(
        "run", "--no-report", f, "--failed-from", first, "--seed", "4", "-o", tmp_path / "other"
    )
    assert r.returncode == 2 and not (tmp_path / "other").exists()
    assert r.stderr.strip() == (
        f"--failed-from {first}: case c0001_x2.5 (seed {rows[1]['seed']}) is not a case of "
        "mixed (another campaign or seed); rerun with the run's campaign.yaml"
    )


def test_several_files_run_each_into_its_own_directory_with_the_worst_exit_code(tmp_path):
    ok = write(tmp_path, MIXED, "ok.yaml")
    failing = write(tmp_path, MIXED + "expect: {min_success_rate: 1}\n", "failing.yaml")
    junit = tmp_path / "junit.xml"
    r = dockctl(
        "run",
        "--no-report",
        ok,
        failing,
        "--logs",
        "none",
        "--json",
        "--junit",
        junit,
        cwd=tmp_path,
    )
    assert r.returncode == 1
    doc = json.loads(r.stdout)  # one document, nothing else
    assert doc["exit_code"] == 1 and [x["exit_code"] for x in doc["runs"]] == [0, 1]
    dirs = [tmp_path / x["run_dir"] for x in doc["runs"]]
    assert dirs[0] != dirs[1] and all((d / "summary.json").exists() for d in dirs)
    assert all(d.parent == tmp_path / "runs" and d.name.startswith("mixed-") for d in dirs)
    assert doc["runs"][1]["summary"]["expectations"][0]["ok"] is False
    from xml.etree import ElementTree as ET

    assert len(ET.parse(junit).getroot().findall("testsuite")) == 4
    bad = write(tmp_path, "name: x\nseed: [1]\n", "bad.yaml")
    r = dockctl("run", "--no-report", ok, bad, cwd=tmp_path)
    assert (
        r.returncode == 2
        and r.stderr.strip() == f"{bad}:2:7: seed: Input should be a valid integer"
    )
    assert len(list((tmp_path / "runs").iterdir())) == 2  # nothing ran
    r = dockctl("run", "--no-report", ok, failing, "-o", tmp_path / "x")
    assert r.returncode == 2
    assert r.stderr.strip() == "-o, --resume, --only and --failed-from name one run: give one FILE"


def test_quiet_prints_nothing_and_verbose_prints_the_set_up(tmp_path):
    f = write(tmp_path, MIXED + "expect: {min_success_rate: 1}\n")
    r = dockctl("run", "--no-report", f, "-o", tmp_path / "q", "-q", "--logs", "none")
    assert r.returncode == 1 and r.stdout == ""
    assert r.stderr.strip() == (
        f"{f}: expectation FAILED: success_rate = 0.5 should be at least 1 (off by 0.5)"
    )
    r = dockctl("run", "--no-report", f, "-o", tmp_path / "v", "-v", "-j", "1", "--logs", "none")
    first = r.stderr.splitlines()[0]
    assert (
        first == f"{f}: 2 cases into {tmp_path / 'v'} (logs: none, 1 workers, 0 already finished)"
    )
    assert r.stderr.count("succeeded,") == 2  # a progress line per batch
    assert ["c0001_x2.5", "timeout"] in [line.split()[:2] for line in r.stdout.splitlines()]
