"""Attacks on a run directory, on the files dockctl reads and on its processes, each with
what dockctl does about it (the README's "Interruptions and failures")."""

from __future__ import annotations

import json
import os
import shutil
import threading

import pytest
from test_cli import QUICK, dockctl, write

from dockctl import campaign, runs

# --- bounded reads: regular files only, at most the limit -----------------------------------


def _fifo(path):
    os.mkfifo(path)
    return path


@pytest.mark.parametrize(
    ("target", "kind"), [("/dev/zero", "a character device"), (None, "a named pipe")]
)
def test_a_campaign_file_that_is_a_device_or_a_pipe_is_refused_unread(tmp_path, target, kind):
    f = tmp_path / "c.yaml"
    if target is None:
        _fifo(f)
    else:
        f.symlink_to(target)
    r = dockctl("validate", f)  # a FIFO with no writer used to hang; /dev/zero to eat memory
    assert (r.returncode, r.stderr) == (2, f"{f}: is {kind}, not a regular file\n")


def test_a_campaign_file_over_the_limit_is_refused_without_being_read(tmp_path):
    f = tmp_path / "c.yaml"
    with open(f, "wb") as fh:
        fh.truncate(10**12)  # sparse: a terabyte that costs nothing unless read
    r = dockctl("validate", f)
    assert (r.returncode, r.stderr) == (2, f"{f}: larger than 20,000,000 bytes; refused\n")


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished QUICK run (6 cases, logs none) and its campaign file."""
    tmp = tmp_path_factory.mktemp("finished")
    f = write(tmp, QUICK)
    assert dockctl("run", f, "-o", tmp / "run", "--logs", "none", "-j", "1").returncode == 0
    return f, tmp / "run"


def _copy(run_dir, to):
    shutil.copytree(run_dir, to)
    (to / runs.LOCK).unlink(missing_ok=True)
    return to


def test_state_files_that_are_devices_are_refused(tmp_path, finished):
    f, run_dir = finished
    d = _copy(run_dir, tmp_path / "r")
    (d / "summary.json").unlink()
    (d / "summary.json").symlink_to("/dev/zero")
    r = dockctl("report", d)
    assert (r.returncode, r.stderr) == (
        2,
        f"{d / 'summary.json'}: is a character device, not a regular file\n",
    )
    (d / runs.JOURNAL).unlink()
    (d / runs.JOURNAL).symlink_to("/dev/zero")
    r = dockctl("run", f, "-o", d, "--resume")
    assert (r.returncode, r.stderr) == (
        2,
        f"{d / runs.JOURNAL}: is a character device, not a regular file\n",
    )


# --- the journal belongs to its run ---------------------------------------------------------


def _cases(run_dir):
    return json.loads((run_dir / "summary.json").read_text())["cases"]


def test_journal_rows_of_a_run_with_another_seed_are_skipped_and_run_again(tmp_path, finished):
    f, run_dir = finished
    other = tmp_path / "seed7"
    assert dockctl("run", f, "-o", other, "--seed", "7", "--logs", "none").returncode == 0
    clean7 = _cases(other)
    (other / "summary.json").unlink()
    shutil.copy(run_dir / runs.JOURNAL, other / runs.JOURNAL)  # seed 3's rows, under seed 7
    r = dockctl("run", f, "-o", other, "--seed", "7", "--resume", "-q")
    assert r.returncode == 0, r.stderr
    lines = r.stderr.splitlines()
    assert lines[0] == (
        f"{other / runs.JOURNAL}:1: skipped, written by another run (its campaign, --seed or "
        "--set differ)"
    )
    assert lines[-2:] == ["... and 1 more lines skipped", "the cases of skipped lines run again"]
    summary = json.loads((other / "summary.json").read_text())
    assert summary["campaign"]["seed"] == 7 and summary["campaign"]["complete"]
    assert summary["cases"] == clean7


def test_journal_lines_that_are_not_this_run_s_rows_are_skipped(tmp_path, finished):
    f, run_dir = finished
    d = _copy(run_dir, tmp_path / "r")
    good = (d / runs.JOURNAL).read_text().splitlines()
    row0 = json.loads(good[0])
    attacks = {
        "index 6": {**row0, "index": 6},
        "index -1": {**row0, "index": -1},
        "index 1e30": {**row0, "index": 1e30},
        "index 1.7": {**row0, "index": 1.7},
        "null": None,
        "string": "s",
        "no outcome": {k: v for k, v in row0.items() if k != "outcome"},
        "case 0 as 1": {**row0, "index": 1},
    }
    kept = good[2:]  # cases 0 and 1 are lost, and attacked
    lines = [json.dumps(a) for a in attacks.values()] + kept
    (d / runs.JOURNAL).write_text("\n".join(lines) + "\n")
    (d / "summary.json").unlink()
    r = dockctl("run", f, "-o", d, "--resume", "-q")
    assert r.returncode == 0, r.stderr
    j = d / runs.JOURNAL
    assert r.stderr.splitlines()[:5] == [
        f"{j}:1: skipped, index 6 is not a case of this run",
        f"{j}:2: skipped, index -1 is not a case of this run",
        f"{j}:3: skipped, index 1e+30 is not a case index",
        f"{j}:4: skipped, index 1.7 is not a case index",
        f"{j}:5: skipped, a JSON NoneType, not an object",
    ]
    assert r.stderr.splitlines()[-2:] == [
        "... and 3 more lines skipped",
        "the cases of skipped lines run again",
    ]
    assert _cases(d) == _cases(run_dir)


def test_a_journal_line_cut_by_a_crash_is_dropped_before_appending(tmp_path, finished):
    f, run_dir = finished
    d = _copy(run_dir, tmp_path / "r")
    text = (d / runs.JOURNAL).read_text()
    (d / runs.JOURNAL).write_text(text[: text.index("\n", len(text) // 2) + 40])  # mid-row
    (d / "summary.json").unlink()
    r = dockctl("run", f, "-o", d, "--resume", "-q")
    assert r.returncode == 0, r.stderr
    assert r.stderr.splitlines()[0] == (
        f"{d / runs.JOURNAL}: its last line was cut off (a crash while writing); dropped"
    )
    rows = [json.loads(line) for line in (d / runs.JOURNAL).read_text().splitlines()]
    assert {row["index"] for row in rows} == set(range(6))  # every line whole (case 2 twice)
    assert _cases(d) == _cases(run_dir)


@pytest.mark.parametrize(
    ("manifest", "problem"),
    [
        ("[]", "a list, not an object"),
        ('{"campaign_sha256": "x", "cases": 6}', "logs is None, not one of all, failures, none"),
        ("{", "not valid JSON"),
    ],
)
def test_a_malformed_manifest_is_a_located_exit_2(tmp_path, finished, manifest, problem):
    f, run_dir = finished
    d = _copy(run_dir, tmp_path / "r")
    (d / runs.MANIFEST).write_text(manifest)
    r = dockctl("run", f, "-o", d, "--resume")
    assert r.returncode == 2 and r.stderr.startswith(f"{d / runs.MANIFEST}: ")
    assert problem in r.stderr and len(r.stderr.splitlines()) == 1


def test_a_malformed_summary_is_a_located_exit_2(tmp_path, finished):
    _, run_dir = finished
    d = _copy(run_dir, tmp_path / "r")
    s = json.loads((d / "summary.json").read_text())
    del s["cases"][2]["seed"]
    (d / "summary.json").write_text(json.dumps(s))
    r = dockctl("report", d)
    assert (r.returncode, r.stderr) == (
        2,
        f"{d / 'summary.json'}: not a dockctl summary (case 2: not a summary row (seed: "
        "Field required))\n",
    )
    r = dockctl("run", "--failed-from", d)
    assert r.returncode == 2 and r.stderr.startswith(f"--failed-from: {d / 'summary.json'}: ")


def test_a_run_in_python_reads_only_its_own_journal(tmp_path, finished):
    f, run_dir = finished
    c = campaign.load(f).campaign
    d = _copy(run_dir, tmp_path / "r")
    run = runs.Run.resume(c, f, d)
    assert sorted(run.rows) == list(range(6)) and run.notices == [] and run.pending() == []
    run.close()


def test_fifo_state_file_does_not_hang(tmp_path, finished):
    f, run_dir = finished
    d = _copy(run_dir, tmp_path / "r")
    (d / runs.TRACKS).unlink(missing_ok=True)
    _fifo(d / runs.TRACKS)
    timer = threading.Timer(60, lambda: os.open(d / runs.TRACKS, os.O_WRONLY))  # unblock a hang
    timer.start()
    try:
        r = dockctl("report", d)
    finally:
        timer.cancel()
    assert (r.returncode, r.stderr) == (
        2,
        f"{d / runs.TRACKS}: is a named pipe, not a regular file\n",
    )
