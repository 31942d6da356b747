"""Nothing lost: hostile input, interruption, resume, dead workers and failing cases."""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from commands import cases, dockctl, write
from mcap.reader import make_reader
from procs import children

from dockctl import campaign
from dockctl.runner import batch
from dockctl.runner.batch import Calls, Plan
from dockctl.runner.local import execute

pytestmark = pytest.mark.process  # worker pools, signals and dockctl processes

HOSTILE = {
    "empty": (b"", "{f}: the file is empty"),
    "garbage": (bytes(range(256)) * 4, "{f}: binary data, not a YAML file"),
    "not_utf8": (b"name: \xff\xfe\n", "{f}: not UTF-8 text (byte 6)"),
    "syntax": (
        b"name: a\nbase: {current: {speed: 0.1}\n",
        "{f}:3:1: YAML syntax error: did not find expected ',' or '}'",
    ),
    "billion_laughs": (
        b'a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n'
        + b"".join(
            f"{n}: &{n} [{','.join(['*' + p] * 9)}]\n".encode()
            for p, n in zip("abcdefgh", "bcdefghi", strict=True)
        ),
        "{f}: more than 200,000 values (aliases expanded); refused",
    ),
    "deep": (
        b"name: a\nbase: " + b"[" * 3000 + b"]" * 3000 + b"\n",
        "YAML syntax error: exceeded maximum nesting depth",
    ),
    "huge_float": (
        b"name: a\nbase: {current: {speed: 1e999}}\n",
        "{f}:2:25: base.current.speed: Input should be a valid number",  # YAML reads a string
    ),
    "huge_int": (
        b"name: a\nbase: {time_limit_s: 1" + b"0" * 400 + b"}\n",
        "{f}:2:22: base.time_limit_s: Input should be a valid number",
    ),
    "nan": (
        b"name: a\nbase: {current: {speed: .nan}}\n",
        "{f}:2:25: base.current.speed: Input should be a finite number",
    ),
    "inf": (
        b"name: a\nbase: {start: {x: -.inf}}\n",
        "{f}:2:19: base.start.x: Input should be a finite number",
    ),
    "negative_dt": (
        b"name: a\nbase: {dt: -0.01}\n",
        "{f}:2:12: base.dt: Input should be greater than 0",
    ),
    "zero_dt": (b"name: a\nbase: {dt: 0}\n", "{f}:2:12: base.dt: Input should be greater than 0"),
    "product": (
        b"name: a\nsweep:\n"
        + b"".join(
            f"  start.{k}: [{','.join(['0.1'] * 10)}]\n".encode()
            for k in ("x", "y", "u", "v", "w", "heading_deg", "depth_offset")
        ),
        "{f}:3:3: sweep: 10,000,000 cases is more than max_cases (1,000,000)",
    ),
    "duplicate_key": (
        b"name: a\nseed: 1\nseed: 2\n",
        "{f}:3:1: seed: duplicate key (first at line 2)",
    ),
    "python_tag": (
        b'name: !!python/object/apply:os.system ["touch pwned"]\n',
        "{f}:1:7: name: YAML tag 'tag:yaml.org,2002:python/object/apply:os.system' is not allowed",
    ),
    "tabs": (
        b"name: a\nbase:\n\tdt: 0.01\n",
        "{f}:3:1: YAML syntax error: found character that cannot start any token",
    ),
    "long_line": (
        b"name: " + b"x" * 5_000_000 + b"\n",
        "{f}:1:7: name: String should match pattern",
    ),
    "not_a_mapping": (b"- 1\n- 2\n", "{f}:1:1: a campaign file must be a mapping of keys"),
}


@pytest.mark.parametrize("kind", sorted(HOSTILE))
def test_hostile_input_is_refused_with_a_located_message_and_nothing_written(tmp_path, kind):
    data, expected = HOSTILE[kind]
    f = tmp_path / "in.yaml"
    f.write_bytes(data)
    out = tmp_path / "out"
    r = dockctl("run", f, "-o", out)
    assert r.returncode == 2, r.stderr[-500:]
    assert expected.replace("{f}", str(f)) in r.stderr
    assert "Traceback" not in r.stderr and r.stdout == ""
    assert not out.exists()
    assert not (tmp_path / "pwned").exists()


def test_a_byte_order_mark_is_accepted(tmp_path):
    f = tmp_path / "bom.yaml"
    f.write_bytes("\ufeffname: bom\nbase: {steps: docking, time_limit_s: 0.5}\n".encode())
    r = dockctl("run", "--no-report", f, "-o", tmp_path / "out", "--logs", "none")
    assert r.returncode == 0, r.stderr


@pytest.mark.parametrize("what", ["directory", "missing"])
def test_a_directory_or_a_missing_file_is_refused(tmp_path, what):
    f = tmp_path / "x.yaml"
    if what == "directory":
        f.mkdir()
    r = dockctl("validate", f)
    assert r.returncode == 2
    assert r.stderr.strip() == (
        f"{f}: is a directory, not a regular file" if what == "directory" else f"{f}: no such file"
    )


def test_an_unwritable_output_directory_is_detected_before_simulating(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    r = dockctl("run", "scenarios/smoke.yaml", "-o", blocker / "out")
    assert r.returncode == 2
    assert r.stderr.strip() == f"{blocker / 'out'}: cannot write there (Not a directory)"


def test_a_full_disk_is_detected_before_simulating(tmp_path, monkeypatch):
    from dockctl import runner as runs
    from dockctl.runner import directory

    def full(path):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(directory, "probe_write", full)
    loaded = campaign.load("scenarios/smoke.yaml")
    with pytest.raises(runs.RunError) as exc:
        runs.Run.create(loaded.campaign, "scenarios/smoke.yaml", tmp_path / "out")
    assert str(exc.value) == f"{tmp_path / 'out'}: cannot write there (No space left on device)"
    assert not any((tmp_path / "out").iterdir())


SLOW = """\
name: slow
seed: 4
batch_size: 2
base:
  steps: docking
  time_limit_s: 12
  dt: 0.001  # ten times the steps: the compiled core would finish before a signal lands
  camera: {pixel_noise_px: 0.5}
sweep:
  start.x: [-0.4, -0.2, 0.0, 0.2]
  start.y: [-0.3, 0.0, 0.3]
"""


def _wait_for_parts(path: Path, n: int, proc, timeout: float = 120.0) -> None:
    """Until the journal at path holds n parts (batches finished)."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if path.is_dir() and len(list(path.glob("*.parquet"))) >= n:
            return
        assert proc.poll() is None, "the run ended before it could be interrupted"
        time.sleep(0.05)
    raise AssertionError("no progress")


def _start(args):
    cmd = [sys.executable, "-m", "dockctl", *map(str, args)]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _interrupt(f, out, sig, *args) -> str:
    """Start a run, send sig once a batch (two cases) is journalled; the run must exit 130."""
    proc = _start(["run", f, "-o", out, *args])
    _wait_for_parts(out / "journal", 1, proc)
    proc.send_signal(sig)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    return stderr


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("full")
    f = write(tmp, SLOW)
    r = dockctl("run", f, "-o", tmp / "run", "--logs", "all", "-j", 2, "--no-report")
    assert r.returncode == 0, r.stderr
    return tmp / "run"


def _valid_mcap(path: Path) -> None:
    with open(path, "rb") as f:
        s = make_reader(f).get_summary()
    assert s is not None and s.statistics.message_count > 0


def test_sigint_leaves_valid_files_and_resume_gives_the_uninterrupted_cases(
    tmp_path, uninterrupted
):
    f = write(tmp_path, SLOW)
    out = tmp_path / "run"
    stderr = _interrupt(f, out, signal.SIGINT, "--logs", "all", "-j", 2)
    assert "interrupted:" in stderr and "--resume" in stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["campaign"]["complete"] is False
    assert 2 <= len(cases(out)) < 12 and not (out / "journal").exists()  # in the table
    assert (
        "INCOMPLETE: the report covers the cases that finished" in (out / "report.html").read_text()
    )
    logs = sorted((out / "logs").iterdir())
    assert logs and all(p.suffix == ".mcap" for p in logs)  # no temporary leftovers
    for p in logs:
        _valid_mcap(p)
    r = dockctl("run", f, "-o", out, "--resume", "-j", 2, "--no-report")
    assert r.returncode == 0, r.stderr
    resumed = json.loads((out / "summary.json").read_text())
    assert resumed["campaign"]["complete"] is True
    assert (out / "cases.parquet").read_bytes() == (uninterrupted / "cases.parquet").read_bytes()
    assert len(list((out / "logs").glob("*.mcap"))) == 12
    assert (out / "tracks.jsonl").read_bytes() == (uninterrupted / "tracks.jsonl").read_bytes()


def test_sigterm_is_handled_like_sigint(tmp_path):
    f = write(tmp_path, SLOW)
    out = tmp_path / "run"
    _interrupt(f, out, signal.SIGTERM, "--logs", "none", "-j", 1)
    assert json.loads((out / "summary.json").read_text())["campaign"]["complete"] is False


def test_resume_refuses_another_campaign(tmp_path):
    f = write(tmp_path, SLOW)
    out = tmp_path / "run"
    assert (
        dockctl("run", f, "-o", out, "--logs", "none", "--seed", 5, "--no-report").returncode == 0
    )
    r = dockctl("run", f, "-o", out, "--resume")
    assert r.returncode == 2
    assert r.stderr.strip() == (
        f"{f}: not the campaign of the run in {out} (its content hash differs); resume with the same file, --seed, --set and vehicle files"
    )
    r = dockctl("run", f, "-o", tmp_path / "nothing", "--resume")
    assert (
        r.returncode == 2
        and r.stderr.strip() == f"{tmp_path / 'nothing'}: no run to resume (no run.json)"
    )


def test_a_killed_worker_loses_only_its_batch_which_runs_again(tmp_path, uninterrupted):
    f = write(tmp_path, SLOW)
    out = tmp_path / "run"
    proc = _start(["run", f, "-o", out, "--logs", "all", "-j", 2])
    t0 = time.monotonic()
    while len(children(proc.pid)) < 2:  # the pool's two (the first forked as dockctl starts)
        assert time.monotonic() - t0 < 60 and proc.poll() is None
        time.sleep(0.02)
    time.sleep(0.3)
    os.kill(children(proc.pid)[0], signal.SIGKILL)
    stdout, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 0, stderr
    assert "worker process died (exit code -9); running them again in a fresh process" in stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["campaign"]["complete"] is True
    assert (out / "cases.parquet").read_bytes() == (uninterrupted / "cases.parquet").read_bytes()


def _plan(tmp_path, text):
    c = campaign.load(write(tmp_path, text)).campaign
    return Plan(campaign=c, logs="none", log_dir=None), campaign.case_count(c)


def test_a_batch_whose_worker_always_dies_is_recorded_as_error(tmp_path, monkeypatch):
    plan, n = _plan(tmp_path, SLOW)
    monkeypatch.setattr(
        batch, "run_batch", lambda worker, indices: os._exit(7)
    )  # forked workers inherit it
    done, notes = [], []
    execute(plan, plan.batches(n)[:2], 2, Calls(done.append, notes.append))
    rows = [r for d in done for r in plan.table.rows(d.rows)]
    assert sorted(i for i, _ in rows) == [0, 1, 2, 3]
    assert {r["outcome"] for _, r in rows} == {"error"}
    assert rows[0][1]["error"] == "worker process died (exit code 7); its batch failed twice"
    assert (
        sum("running them again" in m for m in notes) == 2
        and sum("recorded as error" in m for m in notes) == 2
    )


def test_a_case_that_raises_is_recorded_and_its_batch_goes_on(tmp_path, monkeypatch):
    plan, n = _plan(tmp_path, SLOW.replace("time_limit_s: 12", "time_limit_s: 0.5"))
    from dockctl.sim import mission

    real = mission.fly  # an unrecorded case's mission

    def flaky(cs, *rest):
        if tuple(cs[0]["x0"][:2]) == (0.0, 0.3):  # the case starting at x = 0, y = 0.3
            raise FloatingPointError("boom")
        return real(cs, *rest)

    monkeypatch.setattr(mission, "fly", flaky)
    done = []
    execute(plan, plan.batches(n), 1, Calls(done.append))
    by_id = {r["id"]: r for d in done for _, r in plan.table.rows(d.rows)}
    bad = by_id["c0008_x0_y0.3"]
    assert bad["outcome"] == "error" and bad["error"] == "the case raised FloatingPointError: boom"
    assert by_id["c0009_x0.2_y-0.3"]["outcome"] == "timeout"
    assert sum(r["outcome"] == "error" for r in by_id.values()) == 1 and len(by_id) == 12


def test_a_diverged_case_logs_finite_numbers_only(tmp_path):
    from conftest import PAPER_DOCKING

    from dockctl import logs
    from dockctl.sim.mission import simulate_packed
    from dockctl.sim.pack import pack
    from dockctl.sim.row import case_row

    consts = pack([PAPER_DOCKING])
    consts[0]["D"] = -300.0
    [r] = simulate_packed(consts, [0], record=True)
    assert r.outcome == "diverged"
    row = case_row("c0000", {}, 0, r, "x.mcap")
    json.dumps(row, allow_nan=False)
    path = tmp_path / "d.mcap"
    with logs.CaseLog(path, logs.LoggedCase("c0000", 0, "d", {}, PAPER_DOCKING)) as log:
        log.write(r, row)
    from test_mcaplog import decoded  # JSON is checked for non-finite numbers as it decodes

    for _, _, _, doc in decoded(path):
        numbers = [v for v in doc.values() if isinstance(v, float)]
        assert all(math.isfinite(v) for v in numbers)
