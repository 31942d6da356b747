"""Smaller defects of the second hardening round (issue 29, item 10), each reproduced: signals at
the start and the end of a run, a deleted log, a --set of a section, swept values that differ
in their seventh digit, report --write beside a run, empty arguments, YAML's own surprises."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest
from commands import QUICK, copied_run, dockctl, finished_run, write

from dockctl import rundir

pytestmark = pytest.mark.process  # worker pools, signals and dockctl processes

LOGGED = QUICK.replace("batch_size: 2", "batch_size: 2\nreport: {detail_cases: [c0000, c0001]}")


@pytest.fixture(scope="module")
def logged(tmp_path_factory):
    """A finished QUICK run with every case logged, two cases to detail in its report (drawn by
    the tests that look at it)."""
    return finished_run(tmp_path_factory.mktemp("logged"), LOGGED, "--logs", "all", "--no-report")


def _start(*args):
    cmd = [sys.executable, "-m", "dockctl", *map(str, args)]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _when(predicate, timeout=120):
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.01)


# --- signals ----------------------------------------------------------------------------------


@pytest.mark.parametrize("stops", [1, 2])
def test_a_ctrl_c_while_the_report_is_drawn_finishes_it_and_a_second_skips_it(tmp_path, stops):
    f = write(tmp_path, LOGGED)
    out = tmp_path / "run"
    p = _start("run", f, "-o", out, "--logs", "all", "-j", "1", "--junit", tmp_path / "j.xml")
    _when(lambda: (out / "summary.json").exists())
    for _ in range(stops):
        p.send_signal(signal.SIGINT)
        time.sleep(0.2)
    _, err = p.communicate(timeout=120)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["campaign"]["complete"] is True
    assert (tmp_path / "j.xml").exists()  # written after the report, either way
    assert "writing the summary and report (Ctrl-C again skips the report)" in err
    assert "Traceback" not in err
    if stops == 1:
        assert p.returncode == 0, err
        assert (out / "report.html").exists()
    else:
        assert p.returncode == 130, err
        assert not (out / "report.html").exists()
        assert not [n for n in os.listdir(out) if n.endswith(".tmp")]
        assert err.splitlines()[-1] == (
            f"{out / 'report.html'}: not written (interrupted); the summary is complete: "
            f"dockctl report {out} --write draws it"
        )
        r = dockctl("report", out, "--write")
        assert r.returncode == 0 and (out / "report.html").exists()


@pytest.mark.parametrize("delay", [0.1, 0.3, 0.6])
def test_sigterm_during_start_up_exits_130_without_a_traceback(tmp_path, delay):
    f = write(tmp_path, QUICK)
    p = _start("run", f, "-o", tmp_path / "r")
    time.sleep(delay)
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=120)
    if p.returncode == -signal.SIGTERM:  # before the interpreter reached dockctl's handler (its
        # own start-up can take longer than 0.1 s on a loaded machine): killed as any program
        # is, and nothing written
        assert delay == 0.1 and err == "" and not (tmp_path / "r").exists()
    else:
        assert p.returncode in (130, 0), (p.returncode, err)
    assert "Traceback" not in err


# --- a run's files changed after it ------------------------------------------------------------


def test_a_deleted_log_is_a_note_in_the_report_and_resume_writes_it_again(tmp_path, logged):
    f, run_dir = logged
    d = copied_run(run_dir, tmp_path / "r")
    log = d / "logs" / "c0001_x-0.3.mcap"
    original = log.read_bytes()
    log.unlink()
    r = dockctl("report", d, "-o", tmp_path / "r.html")
    assert r.returncode == 0, r.stderr
    page = (tmp_path / "r.html").read_text()
    assert f"No figures: {log}: no such file." in page
    assert page.count("<h2>Case ") == 2
    r = dockctl("run", f, "-o", d, "--resume", "-j", "1", "--no-report")
    assert r.returncode == 0, r.stderr
    assert log.read_bytes() == original  # the same case, simulated again: the same bytes


def test_a_bad_tracks_file_is_named_and_the_report_drawn_without_it(tmp_path, logged):
    _, run_dir = logged
    d = copied_run(run_dir, tmp_path / "r")
    (d / "tracks.jsonl").write_text('{"bad\n')
    r = dockctl("report", d, "-o", tmp_path / "r.html")
    assert r.returncode == 0, r.stderr
    assert r.stderr.splitlines() == [
        f"{d / 'tracks.jsonl'}:1: skipped, not JSON (cut off by a crash?)",
        "the plan view leaves out the cases of skipped lines",
    ]


def test_report_write_is_announced_and_waits_for_no_run(tmp_path, logged):
    import fcntl

    _, run_dir = logged
    d = copied_run(run_dir, tmp_path / "r")
    r = dockctl("report", d, "--write")
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines()[-1] == (f"rewrote summary.json, summary.md, report.html in {d}")
    before = {p.name: p.stat().st_mtime_ns for p in d.iterdir()}
    fd = os.open(d / rundir.LOCK, os.O_RDWR | os.O_CREAT)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)  # a run writing there
        r = dockctl("report", d, "--write")
    finally:
        os.close(fd)
    assert (r.returncode, r.stderr) == (2, f"{d}: another dockctl run is writing there\n")
    assert {p.name: p.stat().st_mtime_ns for p in d.iterdir()} == before


# --- values -------------------------------------------------------------------------------------


def test_a_set_of_a_section_keeps_the_fields_it_does_not_name(tmp_path):
    f = write(
        tmp_path,
        "name: s\nbase:\n  steps: docking\n  time_limit_s: 1\n"
        "  current: {speed: 0.1, direction_deg: 150}\n",
    )
    r = dockctl(
        "run",
        "--no-report",
        f,
        "-o",
        tmp_path / "r",
        "--set",
        "current={speed: 0.3}",
        "--logs",
        "none",
    )
    assert r.returncode == 0, r.stderr
    resolved = (tmp_path / "r" / "campaign.yaml").read_text()
    assert "  current:\n    speed: 0.3\n    direction_deg: 150.0\n" in resolved


def test_swept_values_that_differ_in_the_seventh_digit_are_two_groups(tmp_path):
    f = write(
        tmp_path,
        "name: s\nbase: {steps: docking, time_limit_s: 0.5}\n"
        "sweep:\n  start.x: [0.1000001, 0.1000002]\n",
    )
    assert dockctl("run", "--no-report", f, "-o", tmp_path / "r", "--logs", "none").returncode == 0
    by_axis = json.loads((tmp_path / "r" / "summary.json").read_text())["aggregate"]["by_axis"]
    assert list(by_axis["start.x"]) == ["0.1000001", "0.1000002"]


def test_a_number_yaml_reads_as_text_says_why(tmp_path):
    f = write(tmp_path, "name: s\nbase:\n  dt: 1e-3\n")
    r = dockctl("validate", f)
    assert (r.returncode, r.stderr) == (
        2,
        f"{f}:3:7: base.dt: Input should be a valid number (YAML reads 1e-3, with no dot, as "
        "text: write 1.0e-3 or 0.001)\n",
    )


def test_a_control_character_in_yaml_is_located(tmp_path):
    f = tmp_path / "c.yaml"
    f.write_text("name: s\nbase:\n  dt: 0.01\x07\n")
    r = dockctl("validate", f)
    assert (r.returncode, r.stderr) == (
        2,
        f"{f}:3:11: YAML syntax error: character '\\x07' is not allowed in YAML (control "
        "characters are not allowed)\n",
    )


@pytest.mark.parametrize(
    "args, problem",
    [
        (["-o", ""], "an empty argument after -o"),
        (["--output="], "an empty argument in --output="),
        (["--junit", ""], "an empty argument after --junit"),
    ],
)
def test_an_empty_argument_is_refused_before_anything_is_written(tmp_path, args, problem):
    r = dockctl("run", "scenarios/smoke.yaml", *args, cwd=tmp_path)
    assert (r.returncode, r.stderr) == (2, f"{problem}: name a file, a directory or a value\n")
    assert list(tmp_path.iterdir()) == []
