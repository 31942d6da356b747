"""The run's lifetime as a Python user drives it (run.lifetime), and the log writer's guarantee."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from commands import QUICK, cases, dockctl, kept_rows, write

from dockctl import campaign, logs, rundir
from dockctl import runner as runs
from dockctl.runner.local import Local

pytestmark = pytest.mark.process  # worker pools, signals and dockctl processes

ONE_PROCESS = runs.Options(logs="none", executor=Local(1))


def test_a_run_driven_from_python_gives_the_cli_s_result(tmp_path):
    f = write(tmp_path, QUICK)
    c = campaign.load(f).campaign
    run = runs.Run.open(c, f, tmp_path / "py", ONE_PROCESS)
    run.execute()
    summary = run.finish()
    assert run.complete and summary["campaign"]["complete"] and len(cases(run.dir)) == 6
    assert (
        dockctl("run", "--no-report", f, "-o", tmp_path / "cli", "--logs", "none").returncode == 0
    )
    on_disk = json.loads((tmp_path / "cli/summary.json").read_text())
    assert on_disk == summary == json.loads((tmp_path / "py/summary.json").read_text())
    assert cases(tmp_path / "cli") == cases(tmp_path / "py")


def test_a_resumed_run_redoes_only_the_batches_it_had_not_finished(tmp_path):
    f = write(tmp_path, QUICK)
    c = campaign.load(f).campaign
    run = runs.Run.create(c, f, tmp_path / "r", ONE_PROCESS)
    assert list(map(list, run.pending())) == [[0, 1], [2, 3], [4, 5]]  # batch_size 2
    run.execute()
    with pytest.raises(runs.RunError, match="another dockctl run is writing there"):
        runs.Run.resume(c, f, tmp_path / "r")  # while the first one holds it
    parts = sorted((tmp_path / "r" / rundir.PARTS).iterdir())
    assert [p.name for p in parts] == ["00000000.parquet", "00000001.parquet", "00000002.parquet"]
    run.close()
    parts[2].unlink()  # the last batch's part never written: a crash
    again = runs.Run.resume(c, f, tmp_path / "r")
    assert list(map(list, again.pending())) == [[4, 5]] and np.flatnonzero(
        again.ledger.done
    ).tolist() == [
        0,
        1,
        2,
        3,
    ]
    again.finish(report=False)  # the table, from the parts (removed)
    assert not (tmp_path / "r" / rundir.PARTS).exists() and len(cases(tmp_path / "r")) == 4
    kept_rows(tmp_path / "r", lambda i: i < 3)  # c0003 lost
    again = runs.Run.resume(c, f, tmp_path / "r")
    assert list(map(list, again.pending())) == [
        [2, 3],
        [4, 5],
    ]  # a batch partly in the table runs again whole
    assert np.flatnonzero(again.ledger.done).tolist() == [0, 1]
    again.close()
    with pytest.raises(runs.RunError, match="content hash differs"):
        runs.Run.resume(c.model_copy(update={"seed": 9}), f, tmp_path / "r")
    with pytest.raises(runs.RunError, match="other cases selected"):
        runs.Run.resume(c, f, tmp_path / "r", runs.Options(selected=[1]))


def test_default_run_directories_are_unique(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    c = campaign.load(write(tmp_path, QUICK)).campaign
    dirs = {runs.Run.create(c, "c.yaml").dir for _ in range(3)}
    assert len(dirs) == 3 and all(d.parent.name == "runs" for d in dirs)


def test_a_log_cut_off_by_an_exception_leaves_nothing(tmp_path):
    from conftest import PAPER_DOCKING

    path = tmp_path / "c0000.mcap"
    case = logs.LoggedCase("c0000", 0, "t", {}, PAPER_DOCKING)
    with pytest.raises(RuntimeError), logs.CaseLog(path, case):
        raise RuntimeError("stopped")
    assert list(tmp_path.iterdir()) == []


def test_two_runs_cannot_write_one_directory(tmp_path):
    """Two real processes started together on one -o DIR: one runs, the other is refused
    with exit 2 and touches nothing; the result is a clean run's."""
    import subprocess
    import sys

    f = write(tmp_path, QUICK.replace("time_limit_s: 1.0", "time_limit_s: 6.0"))
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "dockctl", "run", str(f), "-o", str(out), "--force"]
    cmd += ["--logs", "none", "-j", "1"]
    procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE) for _ in "ab"]
    results = sorted((p.wait(timeout=300), p.stderr.read().decode()) for p in procs)
    assert [code for code, _ in results] == [0, 2]
    assert results[1][1].strip() == f"{out}: another dockctl run is writing there"
    clean = tmp_path / "clean"
    assert dockctl("run", "--no-report", f, "-o", clean, "--logs", "none").returncode == 0
    assert (out / "cases.parquet").read_bytes() == (clean / "cases.parquet").read_bytes()


ADOPTED = """\
import sys
from dockctl.runner import worker
worker.start()
[(forked, _, _)] = worker._FORKED
from dockctl.runner import local
started = []
init = local._Worker.__init__
def watched(self, ctx, plan, cases):
    init(self, ctx, plan, cases)
    started.append(self.proc.pid)
local._Worker.__init__ = watched
from dockctl.cli.main import invoke

code = invoke(sys.argv[1:])
forked.join(10)
print(code, [pid == forked.pid for pid in started], worker._FORKED, forked.exitcode is not None)
"""


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_the_worker_forked_as_the_command_starts_is_the_run_s_first(tmp_path, jobs):
    """`dockctl run` forks its first worker before loading the CLI (runner.worker.start): the
    pool adopts it, or a run in this process ends it, and the table is the same."""
    f = write(tmp_path, QUICK)
    args = ["run", str(f), "-o", str(tmp_path / jobs), "-q", "--no-report", "-j", jobs]
    r = subprocess.run([sys.executable, "-c", ADOPTED, *args], capture_output=True, text=True)
    adopted = "[]" if jobs == "1" else "[True, False]"  # 3 batches of 2 on two workers
    assert (r.stdout, r.stderr) == (f"0 {adopted} [] True\n", "")
    assert (
        dockctl("run", f, "-o", tmp_path / "here", "-q", "--no-report", "-j", "1").returncode == 0
    )
    here = (tmp_path / "here/cases.parquet").read_bytes()
    assert (tmp_path / jobs / "cases.parquet").read_bytes() == here
