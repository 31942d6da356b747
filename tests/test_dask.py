"""The Dask executor against the local one: same bytes, a killed worker, interruptions
resumed across executors. A real scheduler and worker processes on 127.0.0.1."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from commands import cases, dockctl, dockctl_process, write
from procs import HAS_PROC, alive, descendants

pytestmark = pytest.mark.dask  # every test runs on a Dask cluster

distributed = pytest.importorskip("distributed", reason="the dask extra is not installed")

DASK = Path(sys.executable).with_name("dask")
CAMPAIGN = """\
name: spread
seed: 5
batch_size: 2
base:
  steps: docking
  time_limit_s: 25
  camera: {pixel_noise_px: 0.5}
monte_carlo:
  cases: 24
  params:
    start.x: {dist: uniform, low: -0.5, high: 0.5}
    start.y: {dist: uniform, low: -0.5, high: 0.5}
"""


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def _cluster():
    """A scheduler and two single-thread worker processes, started by their commands."""
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    procs = [
        subprocess.Popen(
            [DASK, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
            **quiet,
        )
    ]
    for _ in range(2):
        worker = [DASK, "worker", address, "--nthreads", "1", "--no-dashboard"]
        procs.append(subprocess.Popen(worker, **quiet))
    with distributed.Client(address, timeout="30s") as client:
        client.wait_for_workers(2, timeout=60)
    try:
        yield address, procs[1:], procs[0]
    finally:
        for p in procs:
            p.kill()
            p.wait()


@pytest.fixture
def cluster():
    """A cluster of its own, for a test that kills its workers or its scheduler."""
    with _cluster() as c:
        yield c


@pytest.fixture(scope="module")
def shared():
    """A cluster for the tests that leave it as they found it."""
    with _cluster() as c:
        yield c


def _cases(run: Path) -> bytes:
    return (run / "cases.parquet").read_bytes()


@pytest.fixture(scope="module")
def local(tmp_path_factory):
    """The campaign and its cases as the local executor gives them (at any -j: that is
    test_independence's)."""
    tmp = tmp_path_factory.mktemp("local")
    f = write(tmp, CAMPAIGN)
    assert (
        dockctl("run", f, "-o", tmp / "j2", "-j", 2, "--logs", "none", "--no-report").returncode
        == 0
    )
    return f, _cases(tmp / "j2")


def test_a_dask_run_gives_the_local_cases_byte_for_byte(shared, local, tmp_path):
    address, _, _ = shared
    f, expected = local
    out = tmp_path / "dask"
    r = dockctl_process(
        "run",
        f,
        "-o",
        out,
        "--executor",
        "dask",
        "--scheduler",
        address,
        "--logs",
        "none",
        "--no-report",
    )
    assert r.returncode == 0, r.stderr
    assert _cases(out) == expected


def test_a_campaign_that_stops_at_its_answer_stops_at_the_local_case(shared, tmp_path):
    """monte_carlo.until on Dask: the tasks after the answer are cancelled or discarded, and
    the cases and logs are the local executor's."""
    from test_until import UNTIL

    address, _, _ = shared
    f = write(tmp_path, UNTIL)
    runs = {"local": ["-j", "2"], "dask": ["--executor", "dask", "--scheduler", address]}
    for name, how in runs.items():
        r = dockctl_process("run", f, "-o", tmp_path / name, "--logs", "all", "--no-report", *how)
        assert r.returncode == 0, r.stderr
    assert _cases(tmp_path / "dask") == _cases(tmp_path / "local")
    logs = [sorted(p.name for p in (tmp_path / n / "logs").glob("*.mcap")) for n in runs]
    assert logs[0] == logs[1] != []


def test_logs_returned_through_the_scheduler_are_the_logs_written_by_workers(shared, tmp_path):
    address, _, _ = shared
    f = write(tmp_path, CAMPAIGN.replace("cases: 24", "cases: 4"))
    runs = {}
    for via in ("worker", "scheduler"):
        runs[via] = tmp_path / via
        args = ["--executor", "dask", "--scheduler", address, "--logs-via", via]
        assert (
            dockctl_process(
                "run", f, "-o", runs[via], "--logs", "all", "--no-report", *args
            ).returncode
            == 0
        )
    names = sorted(p.name for p in (runs["worker"] / "logs").glob("*.mcap"))
    assert len(names) == 4
    for n in names:
        assert (runs["worker"] / "logs" / n).read_bytes() == (
            runs["scheduler"] / "logs" / n
        ).read_bytes()


def _start(f, out, *args):
    cmd = [
        sys.executable,
        "-m",
        "dockctl",
        "run",
        str(f),
        "-o",
        str(out),
        "--logs",
        "none",
        "--no-report",
    ]
    return subprocess.Popen([*cmd, *map(str, args)], stdout=subprocess.PIPE, stderr=subprocess.PIPE)


def _wait_rows(out: Path, n: int, timeout: float = 120) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        journal = out / "journal"  # a part a batch (of two cases)
        if journal.is_dir() and len(list(journal.glob("*.parquet"))) >= n:
            return
        time.sleep(0.05)
    raise AssertionError("the run did not progress")


def _run_losing(f, out: Path, address: str, lose) -> tuple[int, str]:
    """A Dask run of f at address into out, with lose() called once two cases are in: its
    exit code and stderr."""
    p = _start(f, out, "--executor", "dask", "--scheduler", address)
    _wait_rows(out, 1)
    lose()
    _, err = p.communicate(timeout=300)
    return p.returncode, err.decode()


def test_a_killed_worker_loses_nothing(cluster, local, tmp_path):
    address, workers, _ = cluster
    f, expected = local
    out = tmp_path / "dask"
    code, err = _run_losing(f, out, address, lambda: os.kill(workers[0].pid, signal.SIGKILL))
    assert code == 0, err
    assert _cases(out) == expected


@pytest.mark.parametrize("first, then", [("dask", "local"), ("local", "dask")])
def test_an_interrupted_run_resumes_on_the_other_executor(request, local, tmp_path, first, then):
    # a Dask run to interrupt needs cold workers: warm ones finish it before the signal lands
    address, _, _ = request.getfixturevalue("cluster" if first == "dask" else "shared")
    f, expected = local
    out = tmp_path / "run"
    dask = ["--executor", "dask", "--scheduler", address]
    p = _start(f, out, *(dask if first == "dask" else ["-j", "2"]))
    _wait_rows(out, 1)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, err.decode()
    assert json.loads((out / "summary.json").read_text())["campaign"]["complete"] is False
    run = dockctl_process if then == "dask" else dockctl
    r = run("run", f, "-o", out, "--resume", *(dask if then == "dask" else []))
    assert r.returncode == 0, r.stderr
    assert _cases(out) == expected


def test_a_local_cluster_is_started_without_a_scheduler(local, tmp_path):
    f, expected = local
    out = tmp_path / "lc"
    r = dockctl_process(
        "run", f, "-o", out, "--executor", "dask", "-j", "2", "--logs", "none", "--no-report"
    )
    assert r.returncode == 0, r.stderr
    assert "dask: local cluster of 2 workers, dashboard http" in r.stderr
    assert "Traceback" not in r.stderr and "distributed." not in r.stderr  # nor at its exit
    assert _cases(out) == expected


@pytest.mark.skipif(not HAS_PROC, reason="needs Linux /proc")
def test_a_local_cluster_dies_with_a_killed_dockctl(local, tmp_path):
    f, _ = local
    long_ = write(tmp_path, Path(f).read_text().replace("cases: 24", "cases: 4000"))
    out = tmp_path / "lc"
    p = _start(long_, out, "--executor", "dask", "-j", "2")
    try:
        _wait_rows(out, 1)
        tree = descendants(p.pid)
        assert len(tree) >= 3, tree  # the cluster's process and its two workers
        p.kill()
        p.wait()
        deadline = time.monotonic() + 10
        while any(map(alive, tree)) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not any(map(alive, tree))
    finally:
        p.kill()
        p.communicate()


@pytest.mark.skipif(not HAS_PROC, reason="needs Linux /proc")
def test_a_ctrl_c_in_the_terminal_stops_a_local_cluster_run_as_a_local_one(local, tmp_path):
    f, expected = local
    long_ = write(tmp_path, Path(f).read_text().replace("cases: 24", "cases: 4000"))
    out = tmp_path / "lc"
    cmd = [
        sys.executable,
        "-m",
        "dockctl",
        "run",
        str(long_),
        "-o",
        str(out),
        "--logs",
        "none",
        "--no-report",
    ]
    cmd += ["--executor", "dask", "-j", "2"]
    # its own process group, as a terminal's: the Ctrl-C reaches the cluster's processes too
    p = subprocess.Popen(cmd, stderr=subprocess.PIPE, start_new_session=True)
    try:
        _wait_rows(out, 1)
        tree = descendants(p.pid)
        os.killpg(p.pid, signal.SIGINT)
        _, err = p.communicate(timeout=120)
    finally:
        p.kill()
    assert p.returncode == 130, err.decode()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["campaign"]["complete"] is False
    assert 2 <= summary["aggregate"]["cases"] == len(cases(out)) < 4000
    assert not any(r["error"] for r in cases(out))  # no task was lost
    assert not any(map(alive, tree))


def test_a_local_cluster_that_cannot_start_is_one_clear_error(monkeypatch):
    from dockctl.runner import dask as daskexec

    def refuse(*args, **kwargs):
        raise OSError("no port is free")

    monkeypatch.setattr(distributed, "LocalCluster", refuse)
    said = []
    expected = "the local Dask cluster did not start: OSError: no port is free"
    with pytest.raises(daskexec.DaskError) as raised, daskexec.local_cluster(2, said.append) as at:
        at()
    assert str(raised.value) == expected and said == []


def test_without_the_extra_dask_is_a_clear_exit_2_and_nothing_is_written(tmp_path):
    f = write(tmp_path, CAMPAIGN)
    code = (
        "import sys; sys.modules['distributed'] = None; sys.argv = ['dockctl'] + sys.argv[1:];"
        "from dockctl.__main__ import main; main()"
    )
    out = tmp_path / "run"
    r = subprocess.run(
        [sys.executable, "-c", code, "run", str(f), "-o", str(out), "--executor", "dask"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and not out.exists()
    assert r.stderr.strip() == (
        "--executor dask needs dask and distributed: pip install 'dockctl[dask]'"
    )


def test_workers_that_see_the_run_directory_write_the_logs_themselves(tmp_path):
    """--logs-via auto: the token is where the workers look for it (it was written one folder
    up, so that every log came back through the scheduler)."""
    from dockctl import campaign
    from dockctl.rundir import TOKEN_FILE
    from dockctl.runner.batch import Plan, _writes_logs_here
    from dockctl.runner.dask import Dask

    c = campaign.load(write(tmp_path, CAMPAIGN)).campaign
    (tmp_path / "logs").mkdir()
    plan = Plan(campaign=c, logs="all", log_dir=tmp_path / "logs")
    plan = Dask(jobs=2).plan_for(plan, tmp_path, "hash")
    assert (tmp_path / "logs" / TOKEN_FILE).read_text() == plan.token
    assert plan.logs_via == "auto" and _writes_logs_here(plan)
    up = Plan(campaign=c, logs="all", log_dir=tmp_path, logs_via="auto", token=plan.token)
    assert not _writes_logs_here(up)  # one folder up, where the token was written before


def test_a_lost_scheduler_is_an_interruption_that_resume_continues(cluster, local, tmp_path):
    address, _, scheduler = cluster
    f, expected = local
    out = tmp_path / "run"
    code, err = _run_losing(f, out, address, scheduler.kill)
    assert code == 130, err
    assert f"dask: lost the scheduler at {address}; the cases not finished are not recorded" in err
    assert "Traceback" not in err and "distributed." not in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["campaign"]["complete"] is False
    assert [r["error"] for r in cases(out) if r["outcome"] == "error"] == []
    r = dockctl("run", "--no-report", f, "-o", out, "--resume")
    assert r.returncode == 0, r.stderr
    assert _cases(out) == expected


def test_a_run_whose_every_worker_is_gone_says_so_and_stops_after_its_wait(
    cluster, local, tmp_path
):
    """Issue 45, item 20: with every worker killed the scheduler held the tasks, and the run
    waited without a word for ever."""
    address, workers, _ = cluster
    f, expected = local
    out = tmp_path / "run"
    p = _start(f, out, "--executor", "dask", "--scheduler", address, "--worker-wait", 3)
    _wait_rows(out, 1)
    for w in workers:
        w.kill()
    _, err = p.communicate(timeout=300)
    err = err.decode()
    assert p.returncode == 130, err
    lines = err.splitlines()
    assert (
        f"dask: no worker is left at {address}; the run waits 3 s for one (--worker-wait), "
        "then stops as interrupted"
    ) in lines
    assert (
        f"dask: no worker at {address} for 3 s; the cases not finished are not recorded "
        "(start workers, and --resume runs them)"
    ) in lines
    assert "Traceback" not in err and "distributed." not in err
    assert json.loads((out / "summary.json").read_text())["campaign"]["complete"] is False
    r = dockctl("run", "--no-report", f, "-o", out, "--resume")
    assert r.returncode == 0, r.stderr
    assert _cases(out) == expected


def test_a_worker_wait_is_refused_without_dask(local, tmp_path):
    r = dockctl("run", local[0], "-o", tmp_path / "r", "--worker-wait", 5)
    assert (r.returncode, r.stderr) == (2, "--worker-wait: only with --executor dask\n")
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize(
    "address, problem",
    [
        (
            "not a url",
            "not a scheduler's address (tcp://HOST:PORT; schemes tcp, tls, ws, wss, ucx)",
        ),
        (
            "http://127.0.0.1:8787",
            "not a scheduler's address (tcp://HOST:PORT; schemes tcp, tls, ws, wss, ucx)",
        ),
    ],
)
def test_a_scheduler_address_that_is_none_is_refused_before_anything_is_written(
    tmp_path, address, problem
):
    out = tmp_path / "run"
    r = dockctl(
        "run", "scenarios/smoke.yaml", "-o", out, "--executor", "dask", "--scheduler", address
    )
    assert (r.returncode, r.stderr) == (2, f"--scheduler {address}: {problem}\n")
    assert not out.exists()


def test_a_scheduler_with_no_workers_is_refused_before_anything_is_written(tmp_path, monkeypatch):
    from dockctl.runner import dask as daskexec

    monkeypatch.setattr(daskexec, "WORKERS_S", 1.0)
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    cmd = [DASK, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"]
    sched = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        with distributed.Client(address, timeout="30s"):
            pass
        out = tmp_path / "run"
        r = dockctl(
            "run", "scenarios/smoke.yaml", "-o", out, "--executor", "dask", "--scheduler", address
        )
    finally:
        sched.kill()
        sched.wait()
    assert (r.returncode, r.stderr) == (
        2,
        f"--scheduler {address}: no worker joined it within 1 s (start some: dask worker "
        f"{address})\n",
    )
    assert not out.exists()


def test_a_stopped_dask_worker_s_task_is_rerun_after_the_batch_deadline(tmp_path, monkeypatch):
    from dockctl import campaign
    from dockctl.runner import dask as daskexec
    from dockctl.runner import local

    flag = tmp_path / "stopped-once"
    real = daskexec.run_batch

    def stop_once(worker, indices):  # in a forked worker: the first batch stops it, mid-batch
        try:
            fd = os.open(flag, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            return real(worker, indices)
        os.write(fd, str(os.getpid()).encode())
        os.close(fd)
        os.kill(os.getpid(), signal.SIGSTOP)
        return real(worker, indices)

    monkeypatch.setattr(daskexec, "run_batch", stop_once)
    monkeypatch.setattr(local, "DEADLINE_S", 3.0)
    monkeypatch.setattr(local, "S_PER_STEP", 0.0)
    monkeypatch.setattr(daskexec, "POLL_EVERY_S", 0.5)
    c = campaign.load(write(tmp_path, CAMPAIGN.replace("cases: 24", "cases: 6"))).campaign
    plan = local.Plan(campaign=c, logs="none", log_dir=None)
    done, notes = [], []
    t0 = time.monotonic()
    daskexec.execute_dask(plan, plan.batches(6), 2, local.Calls(done.append, notes.append))
    assert time.monotonic() - t0 < 90
    rows = [r for d in done for r in plan.table.rows(d.rows)]
    assert sorted(i for i, _ in rows) == list(range(6))
    assert all(r["outcome"] != "error" for _, r in rows)
    assert any("has not finished a batch within its deadline of 3 s" in m for m in notes), notes
    assert not alive(int(flag.read_text()))
