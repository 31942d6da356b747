"""Attacks on a run directory, on the files dockctl reads and on its processes, each with
what dockctl does about it (the README's "Interruptions and failures")."""

from __future__ import annotations

import json
import os
import shlex
import shutil
import signal
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from commands import (
    QUICK,
    cases,
    copied_run,
    dockctl,
    dockctl_process,
    edited_table,
    finished_run,
    one_chunk_log,
    write,
)
from procs import HAS_PROC, alive, children

from dockctl import campaign, rundir
from dockctl import runner as runs
from dockctl.runner.local import Local

pytestmark = pytest.mark.process  # worker pools, signals and dockctl processes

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
    return finished_run(tmp_path_factory.mktemp("finished"), QUICK, "--logs", "none", "--no-report")


def test_state_files_that_are_devices_are_refused(tmp_path, finished):
    f, run_dir = finished
    d = copied_run(run_dir, tmp_path / "r")
    (d / "summary.json").unlink()
    (d / "summary.json").symlink_to("/dev/zero")
    r = dockctl("report", d)
    assert (r.returncode, r.stderr) == (
        2,
        f"{d / 'summary.json'}: is a character device, not a regular file\n",
    )
    (d / "cases.parquet").unlink()
    (d / "cases.parquet").symlink_to("/dev/zero")
    r = dockctl("run", f, "-o", d, "--resume")  # a state file it would write: not even read
    assert r.returncode == 2
    assert r.stderr.startswith(f"{d / 'cases.parquet'}: is a symbolic link; ")


# --- the journal belongs to its run ---------------------------------------------------------


def test_the_table_of_a_run_with_another_seed_is_skipped_and_its_cases_run_again(
    tmp_path, finished
):
    f, run_dir = finished
    other = tmp_path / "seed7"
    assert (
        dockctl("run", "--no-report", f, "-o", other, "--seed", "7", "--logs", "none").returncode
        == 0
    )
    clean7 = cases(other)
    (other / "summary.json").unlink()
    shutil.copy(run_dir / "cases.parquet", other / "cases.parquet")  # seed 3's, under seed 7
    r = dockctl("run", "--no-report", f, "-o", other, "--seed", "7", "--resume", "-q")
    assert r.returncode == 0, r.stderr
    assert r.stderr.splitlines() == [
        f"{other / 'cases.parquet'}: skipped, written by another run (its campaign, --seed or "
        "--set differ)",
        "the cases of skipped parts run again",
    ]
    summary = json.loads((other / "summary.json").read_text())
    assert summary["campaign"]["seed"] == 7 and summary["campaign"]["complete"]
    assert cases(other) == clean7


def test_a_track_line_cut_by_a_crash_is_dropped_before_appending(tmp_path):
    f, run_dir = finished_run(tmp_path, QUICK, "--logs", "all", "--no-report")
    d = copied_run(run_dir, tmp_path / "r")
    text = (d / rundir.TRACKS).read_text()
    cut = text.index("\n", len(text) // 2) + 40
    (d / rundir.TRACKS).write_text(text[:cut])  # mid-line
    (d / "logs" / "c0005_x0.3.mcap").unlink()  # so that the last case runs again
    r = dockctl("run", "--no-report", f, "-o", d, "--resume", "-q")
    assert r.returncode == 0, r.stderr
    assert r.stderr.splitlines()[0] == (
        f"{d / rundir.TRACKS}: its last line was cut off (a crash while writing); dropped"
    )
    # every line whole, its batch run again, in case order, each the run's that was never cut
    clean = (run_dir / rundir.TRACKS).read_bytes().splitlines()
    lines = (d / rundir.TRACKS).read_bytes().splitlines()
    indices = [json.loads(line)["index"] for line in lines]
    assert indices == sorted(indices) and indices[-2:] == [4, 5]
    assert lines == [clean[i] for i in indices]
    assert cases(d) == cases(run_dir)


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
    d = copied_run(run_dir, tmp_path / "r")
    (d / rundir.MANIFEST).write_text(manifest)
    r = dockctl("run", f, "-o", d, "--resume")
    assert r.returncode == 2 and r.stderr.startswith(f"{d / rundir.MANIFEST}: ")
    assert problem in r.stderr and len(r.stderr.splitlines()) == 1


def test_a_malformed_summary_is_a_located_exit_2(tmp_path, finished):
    _, run_dir = finished
    d = copied_run(run_dir, tmp_path / "r")
    s = json.loads((d / "summary.json").read_text())
    del s["failed_cases"][2]["seed"]
    (d / "summary.json").write_text(json.dumps(s))
    r = dockctl("report", d)
    assert (r.returncode, r.stderr) == (
        2,
        f"{d / 'summary.json'}: not a dockctl summary (failed_cases.2.seed: Field required)\n",
    )
    r = dockctl("run", "--failed-from", d)
    assert r.returncode == 2 and r.stderr.startswith(f"--failed-from: {d / 'summary.json'}: ")


def test_a_run_in_python_reads_only_its_own_journal(tmp_path, finished):
    f, run_dir = finished
    c = campaign.load(f).campaign
    d = copied_run(run_dir, tmp_path / "r")
    run = runs.Run.resume(c, f, d)
    assert run.finished == 6 and run.notices == [] and run.pending() == []
    run.close()


def test_fifo_state_file_does_not_hang(tmp_path, finished):
    f, run_dir = finished
    d = copied_run(run_dir, tmp_path / "r")
    (d / rundir.TRACKS).unlink(missing_ok=True)
    _fifo(d / rundir.TRACKS)
    timer = threading.Timer(60, lambda: os.open(d / rundir.TRACKS, os.O_WRONLY))  # unblock a hang
    timer.start()
    try:
        r = dockctl("report", d)
    finally:
        timer.cancel()
    assert (r.returncode, r.stderr) == (
        2,
        f"{d / rundir.TRACKS}: is a named pipe, not a regular file\n",
    )


# --- --extract-scenario writes a new file, or replaces a regular one with --force -----------


def test_extract_scenario_refuses_devices_links_and_existing_files(tmp_path, finished_logged):
    log = finished_logged
    existing = tmp_path / "mine.yaml"
    existing.write_text("my notes\n")
    link = tmp_path / "link.yaml"
    link.symlink_to(existing)
    r = dockctl("inspect", log, "--extract-scenario", existing)
    assert (r.returncode, r.stderr) == (2, f"{existing}: exists; use --force to replace it\n")
    assert existing.read_text() == "my notes\n"
    r = dockctl("inspect", log, "--extract-scenario", link, "--force")
    assert (r.returncode, r.stderr) == (
        2,
        f"{link}: is a symbolic link; refused (name the file it points to)\n",
    )
    r = dockctl("inspect", log, "--extract-scenario", "/dev/null", "--force")
    assert (r.returncode, r.stderr) == (2, "/dev/null: is a character device; refused\n")
    assert os.path.exists("/dev/null") and not os.path.isfile("/dev/null")
    r = dockctl("inspect", log, "--extract-scenario", existing, "--force", "--json")
    assert r.returncode == 0
    assert existing.read_text().startswith("# dockctl reproduction of one case\n")
    new = tmp_path / "new.yaml"
    assert dockctl("inspect", log, "--extract-scenario", new).returncode == 0
    assert stat.S_IMODE(new.stat().st_mode) == 0o666 & ~_umask()


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


@pytest.fixture(scope="module")
def finished_logged(tmp_path_factory):
    """A log of a finished QUICK case."""
    _, run_dir = finished_run(
        tmp_path_factory.mktemp("logged"), QUICK, "--only", "c0000", "--no-report"
    )
    [log] = (run_dir / "logs").iterdir()
    return log


# --- draws that are not numbers ---------------------------------------------------------------


def test_draws_beyond_floating_point_are_a_located_validation_error(tmp_path):
    f = write(
        tmp_path,
        """\
        name: tn
        base: {steps: docking, time_limit_s: 1.0}
        monte_carlo:
          cases: 4
          params:
            start.y: {dist: truncnormal, mean: 1.0e+300, std: 1.0e-300, low: -1, high: 1}
        """,
    )
    message = (
        f"{f}:6:14: monte_carlo.params.start.y: draws are not finite numbers (the first: "
        "nan); the distribution is beyond floating point\n"
    )
    for command in ("validate", "cases", "run"):
        r = dockctl(command, f, *(["-o", tmp_path / "out"] if command == "run" else []))
        assert (r.returncode, r.stderr) == (2, message), command
    assert not (tmp_path / "out").exists()


# --- control characters from a file never reach the terminal raw ----------------------------


def test_control_characters_in_a_key_are_escaped_and_cannot_forge_a_line(tmp_path):
    f = tmp_path / "c.yaml"
    f.write_text('name: a\nbase:\n  "cur\\x1b[2J\\nx.yaml:1:1: forged": 1\n')
    r = dockctl("validate", f)
    assert r.returncode == 2
    assert r.stderr == (
        f"{f}:3:3: base.cur\\x1b[2J\\nx.yaml:1:1: forged: unknown key "
        "'cur\\x1b[2J\\nx.yaml:1:1: forged'\n"
    )
    r = dockctl("run", f, "--set", "current.speed=\x1b[31m\u202e")
    assert r.returncode == 2 and "\x1b" not in r.stderr and "\u202e" not in r.stderr
    assert r.stderr.startswith("--set current.speed=\\x1b[31m\\u202e: ")


# --- workers die with their parent ----------------------------------------------------------


@pytest.mark.skipif(not HAS_PROC, reason="needs Linux /proc")
def test_workers_of_a_killed_dockctl_die_with_it(tmp_path):
    f = write(tmp_path, QUICK.replace("time_limit_s: 1.0", "time_limit_s: 60.0"))
    cmd = [sys.executable, "-m", "dockctl", "run", str(f), "-o", str(tmp_path / "r"), "-j", "2"]
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        while len(children(p.pid)) < 2 and time.monotonic() < deadline:
            time.sleep(0.1)
        workers = children(p.pid)
        assert len(workers) == 2
        p.kill()
        p.wait()
        deadline = time.monotonic() + 10
        while any(alive(w) for w in workers) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not any(alive(w) for w in workers)
    finally:
        p.kill()
    r = dockctl("run", "--no-report", f, "-o", tmp_path / "r", "--resume", "-q", "--logs", "all")
    assert r.returncode == 0, r.stderr  # the lock died with them too


# --- a full disk --------------------------------------------------------------------------------


def _in_small_filesystem(tmp_path, kib, script):
    """Run a shell script with $M a fresh tmpfs of kib KiB (in a private mount namespace)."""
    m = tmp_path / "m"
    m.mkdir()
    full = f'mount -t tmpfs -o size={kib}k tmpfs "{m}" && export M="{m}" && {script}'
    r = subprocess.run(
        ["unshare", "--mount", "--map-root-user", "sh", "-c", full],
        capture_output=True,
        text=True,
        timeout=600,
    )
    if "mount" in r.stderr and "permission denied" in r.stderr.lower():
        pytest.skip("no mount namespace here")
    return r


@pytest.mark.skipif(shutil.which("unshare") is None, reason="needs unshare (util-linux)")
def test_a_full_disk_names_the_file_keeps_results_and_resumes_to_the_same_cases(tmp_path):
    f = write(tmp_path, QUICK.replace("time_limit_s: 1.0", "time_limit_s: 4.0"))
    clean = tmp_path / "clean"
    assert dockctl("run", f, "-o", clean, "--no-report", "-j", "1").returncode == 0
    logs = sorted(p.stat().st_size for p in (clean / "logs").iterdir())
    kib = (sum(logs[:2]) + 120_000) // 1024  # room for the run's files and two logs at most
    out = tmp_path / "keep"
    py = shlex.quote(sys.executable)
    r = _in_small_filesystem(
        tmp_path,
        kib,
        f'{py} -m dockctl run {f} -o "$M/run" --no-report -j 1; echo "exit $?"; '
        f'cp -a "$M/run" {out}',
    )
    assert r.stdout.splitlines()[-1] == "exit 2", r.stderr
    assert "Traceback" not in r.stderr and "internal error" not in r.stderr
    unwritten = [line for line in r.stderr.splitlines() if "No space left on device" in line]
    assert unwritten and all("/run/logs/c00" in line for line in unwritten)
    assert all(line.endswith("(No space left on device); its result is kept") for line in unwritten)
    rows = {row["id"]: row for row in cases(out)}
    expected = {row["id"]: row for row in cases(clean)}
    missing = [i for i, row in rows.items() if row["log_error"]]
    assert missing and all(rows[i]["outcome"] == expected[i]["outcome"] for i in missing)
    (out / rundir.LOCK).unlink(missing_ok=True)
    r = dockctl("run", f, "-o", out, "--resume", "--no-report", "-q")  # space again
    assert r.returncode == 0, r.stderr
    assert cases(out) == [{**row, "log": row["log"]} for row in cases(clean)]
    for row in cases(out):
        assert (out / row["log"]).read_bytes() == (clean / row["log"]).read_bytes()


@pytest.mark.skipif(shutil.which("unshare") is None, reason="needs unshare (util-linux)")
def test_a_journal_that_cannot_be_written_says_how_to_resume(tmp_path):
    f = write(tmp_path, QUICK)
    py = shlex.quote(sys.executable)
    fill = 'dd if=/dev/zero of="$M/fill" bs=4k 2>/dev/null; '  # after the run's own files
    r = _in_small_filesystem(
        tmp_path,
        200,
        f'{py} -c "import dockctl.cli.main" && '  # warm
        f'( {py} -m dockctl run {f} -o "$M/run" --logs none --no-report -j 1 & '
        f'sleep 0; while [ ! -e "$M/run/run.json" ]; do sleep 0.01; done; {fill} wait $!; '
        f'echo "exit $?" )',
    )
    assert r.stdout.splitlines()[-1] == "exit 2", r.stderr
    assert "Traceback" not in r.stderr and "internal error" not in r.stderr
    last = r.stderr.splitlines()[-1]
    assert "No space left on device" in last and f"dockctl run {f} -o " in last, r.stderr


# --- smaller ones -------------------------------------------------------------------------------


def test_force_into_an_earlier_run_leaves_none_of_its_files(tmp_path, finished):
    f, _ = finished
    out = tmp_path / "r"
    assert dockctl("run", f, "-o", out, "-j", "1", "--no-report").returncode == 0
    assert len(list((out / "logs").iterdir())) == 6
    (out / "notes.txt").write_text("mine\n")
    assert (
        dockctl(
            "run", f, "-o", out, "--force", "--only", "c0001", "-j", "1", "--no-report"
        ).returncode
        == 0
    )
    assert [p.name for p in (out / "logs").iterdir()] == [cases(out)[0]["log"][5:]]
    assert (out / "notes.txt").read_text() == "mine\n"  # not dockctl's: kept


def test_a_record_rate_above_one_per_step_is_announced(tmp_path):
    f = write(tmp_path, "name: a\nbase: {dt: 0.01, record_rate_hz: 200, time_limit_s: 0.5}\n")
    r = dockctl("run", f, "-o", tmp_path / "r", "-q", "--no-report")
    assert r.returncode == 0 and r.stderr == (
        "a: record_rate_hz 200 Hz is above 1/dt = 100 Hz; recorded at 100 Hz\n"
    )
    assert (
        dockctl("run", "--no-report", f, "-o", tmp_path / "n", "-q", "--logs", "none").stderr == ""
    )


def test_a_long_recording_is_thinned_to_bound_memory_and_a_large_one_is_announced(tmp_path):
    from dockctl.campaign.scenario import Scenario
    from dockctl.sim.pack import pack
    from dockctl.sim.timing import MAX_RECORDED_SAMPLES

    [k] = pack([Scenario(time_limit_s=36000.0, record_rate_hz=100.0)])
    assert int(k["n_steps"]) // int(k["record_every"]) + 2 <= MAX_RECORDED_SAMPLES + 2
    [k] = pack([Scenario(time_limit_s=300.0, record_rate_hz=100.0)])
    assert int(k["record_every"]) == 1  # what was asked, when it fits
    c = campaign.load(write(tmp_path, "name: a\nbase: {time_limit_s: 3600}\n")).campaign
    assert runs.recording_notices(c, "all", 10) == [
        "a: a case's log may take up to 70 MB (3600 s recorded at 50 Hz), 0.7 GB for 10 "
        "cases; a lower record_rate_hz, or --logs failures, keeps them smaller"
    ]
    assert runs.recording_notices(c, "none", 10) == []
    long = c.model_copy(update={"base": c.base.model_copy(update={"record_rate_hz": 100.0})})
    assert runs.recording_notices(long, "failures", 10)[0] == (
        "a: record_rate_hz 100 Hz is more than 200,000 samples a case in 3600 s; recorded at 50 Hz"
    )
    short = c.model_copy(update={"base": c.base.model_copy(update={"time_limit_s": 300.0})})
    assert runs.recording_notices(short, "all", 10) == []


def test_the_scene_line_of_a_long_mission_is_bounded():
    from dockctl import logs

    points = [str(k) for k in range(100_000)]
    thin = logs.thinned(points)
    assert len(thin) <= logs.MAX_TRAIL_POINTS + 1 and thin[0] == "0" and thin[-1] == "99999"
    assert logs.thinned(points[:300]) == points[:300]  # short missions: every point


def test_a_long_recorded_mission_s_log_grows_linearly(tmp_path):
    sizes = {}
    for t in (200, 400):
        f = write(
            tmp_path,
            f"name: a\nbase: {{steps: predock, predock_hold: true, "
            f"time_limit_s: {t}, record_rate_hz: 10, current: {{speed: 0.1}}}}\n",
            f"c{t}.yaml",
        )
        assert (
            dockctl("run", f, "-o", tmp_path / str(t), "-j", "1", "-q", "--no-report").returncode
            == 0
        )
        [log] = (tmp_path / str(t) / "logs").iterdir()
        sizes[t] = log.stat().st_size
    assert sizes[400] < 2.3 * sizes[200]  # the scene's line no longer grows with the mission


LOST_INTERRUPT = """\
import sys, time, weakref
import dockctl.__main__ as entry

sys.unraisablehook = entry._reraise_lost_interrupt  # as dockctl's entry point sets it
class A: pass
def callback(_): raise KeyboardInterrupt  # a Ctrl-C landing in a weakref callback
a = A(); ref = weakref.ref(a, callback)
try:
    del a
    time.sleep(5)
    print("lost")
except KeyboardInterrupt:
    print("interrupted")
"""


def test_a_ctrl_c_that_lands_in_a_weakref_callback_is_not_lost():
    """Python cannot raise a KeyboardInterrupt out of a weakref callback (an import's module
    lock has one): it prints "Exception ignored" and goes on, the Ctrl-C lost, which the test
    below met at 0.8 s. dockctl sends the signal again, to land where it can."""
    r = subprocess.run(
        [sys.executable, "-c", LOST_INTERRUPT], capture_output=True, text=True, timeout=60,
        preexec_fn=_default_sigint,  # a suite started in the background ignores SIGINT
    )  # fmt: skip
    assert (r.stdout, r.stderr) == ("interrupted\n", "")


def _default_sigint() -> None:
    """Ctrl-C as a terminal delivers it: a shell's background job inherits it ignored, and
    Python then installs no handler of its own."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_during_start_up_exits_130_without_a_traceback(tmp_path):
    f = write(tmp_path, QUICK)
    # from after the interpreter's own start (40 to 80 ms here), which no program can guard,
    # through dockctl's loading of numpy, pydantic and the core
    for delay in (0.15, 0.3, 0.5, 0.8):
        p = subprocess.Popen(
            [sys.executable, "-m", "dockctl", "run", str(f), "-o", str(tmp_path / f"r{delay}")],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        time.sleep(delay)
        p.send_signal(signal.SIGINT)
        _, stderr = p.communicate(timeout=120)
        assert "Traceback" not in stderr, (delay, stderr)
        assert p.returncode in (130, 0), (delay, p.returncode, stderr)


def test_cases_that_all_finish_in_the_grace_of_a_ctrl_c_make_a_complete_run(tmp_path):
    f = write(tmp_path, QUICK)
    c = campaign.load(f).campaign.model_copy(update={"batch_size": 3})  # 2 batches, 2 workers
    run = runs.Run.create(c, f, tmp_path / "r", runs.Options(logs="none", executor=Local(2)))
    finished = []
    # a stop request once the first batch is in: the second, already running, ends in the grace
    run.execute(on_batch=lambda n, ok: finished.append(n), stop_requests=lambda: len(finished))
    assert finished == [3, 3] and run.complete and not run.interrupted
    summary = run.finish()
    assert summary["campaign"]["complete"] is True and len(cases(run.dir)) == 6


def _first_time(flag: Path) -> bool:
    """True in the one process (of any) that creates flag, which then holds its pid."""
    try:
        fd = os.open(flag, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:
        return False
    os.write(fd, str(os.getpid()).encode())
    os.close(fd)
    return True


def _run_past_a_deadline(tmp_path, monkeypatch) -> list[str]:
    """QUICK's six cases on two workers with a batch deadline of 3 s, whichever worker the
    caller has patched to stop; checks that every case finished, and returns the notices."""
    from dockctl.runner import local as executor

    c = campaign.load(write(tmp_path, QUICK)).campaign
    plan = executor.Plan(campaign=c, logs="none", log_dir=None)
    monkeypatch.setattr(executor, "DEADLINE_S", 3.0)
    monkeypatch.setattr(executor, "S_PER_STEP", 0.0)
    done, notes = [], []
    t0 = time.monotonic()
    executor.execute(plan, plan.batches(6), 2, executor.Calls(done.append, notes.append))
    assert time.monotonic() - t0 < 60
    rows = [r for d in done for r in plan.table.rows(d.rows)]
    assert sorted(i for i, _ in rows) == list(range(6))
    assert all(r["outcome"] != "error" for _, r in rows)
    return notes


def test_a_stopped_worker_s_batch_is_retried_after_its_deadline(tmp_path, monkeypatch):
    from dockctl.runner import batch

    real, flag = batch.run_batch, tmp_path / "stopped-once"

    def stop_once(worker, indices):  # in the forked worker: the first batch stops it, mid-batch
        if _first_time(flag):
            os.kill(os.getpid(), signal.SIGSTOP)
        return real(worker, indices)

    monkeypatch.setattr(batch, "run_batch", stop_once)
    notes = _run_past_a_deadline(tmp_path, monkeypatch)
    assert any("no result within the batch's deadline of 3 s" in m for m in notes), notes
    assert not alive(int(flag.read_text()))


def test_inspect_finds_every_flipped_bit_and_refuses_a_chunk_bomb(tmp_path, finished_logged):
    import random

    from dockctl import logs
    from dockctl.errors import LogError

    data = finished_logged.read_bytes()
    rng = random.Random(7)
    bad = tmp_path / "bad.mcap"
    for _ in range(40):
        b = bytearray(data)
        i = rng.randrange(len(b))
        b[i] ^= 1 << rng.randrange(8)
        bad.write_bytes(b)
        with pytest.raises(LogError, match=f"^{bad}: "):
            logs.inspect(bad)
    # a chunk that says it inflates to 256 MiB, from a few hundred bytes
    import zstandard

    packed = zstandard.ZstdCompressor().compress(bytes(256 << 20))
    bomb = one_chunk_log(tmp_path / "bomb.mcap", "zstd", packed, declared=256 << 20)
    assert bomb.stat().st_size < 20_000
    r = dockctl("inspect", bomb)
    assert (r.returncode, r.stderr) == (
        2,
        f"{bomb}: damaged MCAP file (chunk at byte 25 would inflate to 268,435,456 bytes)\n",
    )


def test_resume_retries_cases_in_error_when_asked(tmp_path, finished):
    f, run_dir = finished
    d = copied_run(run_dir, tmp_path / "r")
    nothing = dict.fromkeys(("time_to_dock_s", "switch_time_s", "end_time_s"))
    error = {"success": False, "outcome": "error", "error": "the case raised MemoryError"}
    edited_table(d, 3, **error, **nothing)
    r = dockctl("run", "--no-report", f, "-o", d, "--resume", "-q")
    assert r.returncode == 3  # an error stays an error on a plain resume
    r = dockctl("run", "--no-report", f, "-o", d, "--resume", "--retry-errors", "-q")
    assert r.returncode == 0, r.stderr
    assert cases(d) == cases(run_dir)
    r = dockctl("run", "--no-report", f, "-o", tmp_path / "x", "--retry-errors")
    assert (r.returncode, r.stderr) == (2, "--retry-errors: only with --resume\n")


def test_a_worker_stopped_halfway_through_sending_its_result_cannot_hang_the_run(
    tmp_path, monkeypatch
):
    from dockctl.runner import worker

    real, flag = worker.send, tmp_path / "stopped-once"

    def half_then_stop(out, message):  # in the forked worker
        if not _first_time(flag):  # the first result only
            return real(out, message)
        data = worker.pickle.dumps(message)
        os.write(out.fileno(), worker.struct.pack("<Q", len(data)) + data[: len(data) // 2])
        os.kill(os.getpid(), signal.SIGSTOP)

    monkeypatch.setattr(worker, "send", half_then_stop)
    notes = _run_past_a_deadline(tmp_path, monkeypatch)
    assert any("deadline of 3 s" in m for m in notes), notes


def test_a_validated_gain_that_makes_cases_diverge_still_ends_with_a_summary(tmp_path):
    """k_ox1 = 400 is within its range (up to 1000); the cases diverge, their peak commands
    are not numbers, and the run ends as any other: a summary, its expectations judged."""
    out = tmp_path / "r"
    r = dockctl_process("run", "scenarios/smoke.yaml", "--set", "observer.k_ox1=400", "-o", out)
    assert r.returncode == 1, r.stderr
    assert "internal error" not in r.stderr and "Warning" not in r.stderr  # nor the workers'
    summary = json.loads((out / "summary.json").read_text())
    assert {c["outcome"] for c in cases(out)} == {"diverged"}
    assert all(c["saturation"]["tau_u"]["peak_command"] is None for c in cases(out))
    assert summary["aggregate"]["saturation"]["tau_u"]["max_peak_command"] is None
    assert (out / "report.html").is_file()


@pytest.mark.parametrize(
    "sets, problem",
    [
        (["time_limit_s=1.0e-12"], "time_limit_s: 1e-12 s is shorter than one step of dt = 0.01 s"),
        (
            ["dt=1.0e-300"],
            "dt: 1e-300 s makes 3e+302 steps of time_limit_s = 300 s; at most 1e+09 (lengthen "
            "dt or shorten the mission)",
        ),
    ],
)
def test_a_step_count_that_could_not_end_is_a_located_error(tmp_path, sets, problem):
    """A mission of no step spun the core forever, and one of 1e302 steps overflowed."""
    args = [a for s in sets for a in ("--set", s)]
    r = dockctl("run", "scenarios/smoke.yaml", *args, "-o", tmp_path / "r")
    assert r.returncode == 2 and not (tmp_path / "r").exists()
    # the problem is the --set value's, and is said at it
    assert r.stderr.strip() == f"--set {sets[0]}: base.{problem}"


def test_a_record_rate_too_low_to_sample_runs(tmp_path):
    """1e-300 Hz at dt = 1e-10 s is a sample every 1e310 steps: once, at the start."""
    sets = ["dt=1.0e-10", "time_limit_s=1.0e-6", "record_rate_hz=1.0e-300"]
    args = [a for s in sets for a in ("--set", s)]
    r = dockctl(
        "run", "scenarios/smoke.yaml", *args, "-o", tmp_path / "r", "-j", "1", "--no-report"
    )
    assert r.returncode == 1, r.stderr  # the cases time out: smoke's expectations fail
    assert {c["outcome"] for c in cases(tmp_path / "r")} == {"timeout"}
