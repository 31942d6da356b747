"""Run a campaign's batches on a Dask cluster: a LocalCluster of `jobs` worker processes, or a
running scheduler (tcp://host:8786). The partition into batches is the local executor's, and
each batch is one task running the same code as a local worker process, so the cases are the
same bytes whichever executor ran them.

A local cluster runs in a child process of its own (_Host), so that it starts while dockctl
loads the campaign. A task whose worker dies is rerun by the scheduler; a task that fails
twice (its own error once retried, or its workers dying) makes its cases `error` with the
reason, as locally.
"""

from __future__ import annotations

import contextlib
import json
import os
import select
import signal
import sys
import time
import uuid
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, NoReturn

from dockctl.campaign import Cases
from dockctl.errors import DockctlError
from dockctl.fsutil import atomic_write_text
from dockctl.run.batch import (
    _WORKER,
    TOKEN_FILE,
    Finished,
    Plan,
    Rows,
    _error,
    _init_worker,
    run_batch,
)
from dockctl.run.local import POLL_S, Interrupted, die_with_parent, remove_partial_logs

# A worker's own monitors share the cores with the simulation: the statistical profiler (a
# stack sample every 10 ms), the event loop's tick check and memory and system sampling. A
# local cluster runs a batch a task, seconds long, and needs none of them that often.
QUIET = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
}
START_S = 60.0  # a local cluster not started by then is an error
CLOSE_S = 2.0  # a local cluster's workers get this long to close
MISSING = "--executor dask needs dask and distributed: pip install 'dockctl[dask]'"


class DaskError(DockctlError):
    """dask or distributed is not installed, or the scheduler cannot be reached."""


try:
    from distributed import WorkerPlugin
except ImportError:  # the optional extra is missing: execute_dask says so
    WorkerPlugin = object


class _DieWithParent(WorkerPlugin):
    """A local cluster's workers die with its host process, which dies with dockctl (never
    set on a cluster's own workers: their lifetime is theirs)."""

    name = "dockctl-die-with-parent"

    def setup(self, worker: Any) -> None:
        die_with_parent()


def batch_task(shared: tuple[Plan, Cases], indices: list[int]) -> Rows:
    """One batch in a Dask worker: the local worker's code, with the campaign expanded once
    by the client (the scattered pair is one object per worker)."""
    plan, cases = shared
    if _WORKER.get("plan") is not plan:
        _WORKER.update(plan=plan, cases=cases)
    return run_batch(indices)


def _config() -> Any:
    """Dask's configuration for dockctl's clients and local clusters (a context manager, or
    set for good when not used as one)."""
    import dask

    # fork: a local worker starts with dockctl's modules imported, as local workers do
    config = {
        "distributed.scheduler.allowed-failures": 1,
        "distributed.worker.multiprocessing-method": "fork",
        **QUIET,
    }
    return dask.config.set(config)


@contextlib.contextmanager
def local_cluster(jobs: int, notify: Callable[[str], None]) -> Iterator[Callable[[], str]]:
    """A LocalCluster of jobs worker processes (a thread each) for the time of the with
    block, hosted by a child process; yields a function that waits for its scheduler's
    address (and notifies its dashboard). Start it as early as possible: the host loads the
    compiled core once and starts the cluster, whose workers are forked from it with the core
    loaded, while this process goes on (loading the campaign, say) on the other core."""
    host = _Host(jobs)
    address: list[str] = []

    def wait_address() -> str:
        if not address:
            message = host.message()
            address.append(message["address"])
            notify(f"dask: local cluster of {jobs} workers, dashboard {message['dashboard']}")
        return address[0]

    try:
        yield wait_address
    finally:
        host.close()


@contextlib.contextmanager
def scheduler_address(
    scheduler: str | None, jobs: int, notify: Callable[[str], None]
) -> Iterator[Callable[[], str]]:
    """A function giving the scheduler's address: scheduler's, or a local cluster's (waited
    for), started on entry so that it starts and its workers load the core while dockctl
    reads the campaign files."""
    if scheduler is not None:
        yield lambda: scheduler
        return
    with local_cluster(jobs, notify) as wait:
        yield wait


class _Host:
    """The child process that hosts a local cluster, and the two pipes to it: up, for its one
    message (a JSON line: the address, or why it failed), and life, whose closing tells it to
    close the cluster and end. The workers inherit up's writing end, so its closing is not
    waited for: the message ends with its line, and a host that failed shows by ending."""

    def __init__(self, jobs: int) -> None:
        up_r, up_w = os.pipe()
        life_r, self.life = os.pipe()
        sys.stdout.flush()
        sys.stderr.flush()
        parent = os.getpid()
        self.pid = os.fork()
        if self.pid == 0:
            os.close(up_r)
            os.close(self.life)
            _host(jobs, up_w, life_r, parent)
        os.close(up_w)
        os.close(life_r)
        self.up = os.fdopen(up_r, "rb", buffering=0)
        self.status: int | None = None

    def ended(self) -> bool:
        if self.status is None:
            pid, status = os.waitpid(self.pid, os.WNOHANG)
            if pid:
                self.status = status
        return self.status is not None

    def message(self) -> dict[str, str]:
        """The host's message, waited for at most START_S."""
        line, deadline = b"", time.monotonic() + START_S
        while not line.endswith(b"\n"):
            if time.monotonic() > deadline:
                raise DaskError(f"the local Dask cluster did not start within {START_S:.0f} s")
            ready = select.select([self.up], [], [], 0.05)[0]
            chunk = self.up.read(65536) if ready else b""
            if chunk:
                line += chunk
            elif self.ended():
                code = os.waitstatus_to_exitcode(self.status)
                line = json.dumps({"error": f"its process ended ({code})"}).encode() + b"\n"
            elif ready:  # the pipe closed: the host is ending
                time.sleep(0.05)
        message = json.loads(line)
        if "error" in message:
            raise DaskError(f"the local Dask cluster did not start: {message['error']}")
        return message

    def close(self) -> None:
        """Tell the host to close its cluster and wait, at most CLOSE_S and a second; then
        kill it (its workers die with it)."""
        os.close(self.life)
        self.up.close()
        deadline = time.monotonic() + CLOSE_S + 1.0
        while not self.ended() and time.monotonic() < deadline:
            time.sleep(0.01)
        if not self.ended():
            os.kill(self.pid, signal.SIGKILL)
            os.waitpid(self.pid, 0)


def _host(jobs: int, up: int, life: int, parent: int) -> NoReturn:
    """The local cluster's process: start the cluster, send its address up, keep it until
    the life pipe closes (dockctl is done, or died), close it. A stop request is dockctl's to
    handle (it cancels the tasks), so this process and its workers ignore SIGINT and SIGTERM."""
    code = 0
    try:
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)
        die_with_parent(parent)
        from dockctl.sim.mission import warm

        warm()  # once, here: the workers are forked from this process
        from distributed import Client, LocalCluster

        _config()  # for good in this process: for workers restarted later too
        cluster = LocalCluster(
            n_workers=jobs, threads_per_worker=1, processes=True, dashboard_address=":0"
        )
        with Client(cluster) as client:
            client.register_plugin(_DieWithParent())
            message = {"address": cluster.scheduler_address, "dashboard": client.dashboard_link}
        os.write(up, json.dumps(message).encode() + b"\n")
        os.close(up)
        os.read(life, 1)  # returns when dockctl closes its end or dies
        cluster.close(timeout=CLOSE_S)
    except BaseException as exc:  # noqa: BLE001 - said to dockctl, which reports it
        code = 1
        with contextlib.suppress(OSError):
            error = {"error": f"{type(exc).__name__}: {exc}"}
            os.write(up, json.dumps(error).encode() + b"\n")
    finally:
        os._exit(code)


def execute_dask(
    plan: Plan,
    batches: Iterable[list[int]],
    jobs: int,
    on_batch: Callable[[Rows], None],
    notify: Callable[[str], None],
    stops: Callable[[], int],
    meanwhile: Callable[[], None],
    scheduler: str | None = None,
) -> None:
    """Run the batches on Dask, at scheduler (or on a local cluster of jobs workers started
    for them); on_batch gets each batch's rows as it finishes. A stop request cancels what
    has not finished and raises Interrupted."""
    if scheduler is None:
        with local_cluster(jobs, notify) as address:
            scheduler = address()
            return execute_dask(plan, batches, jobs, on_batch, notify, stops, meanwhile, scheduler)
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise DaskError(MISSING) from None
    batches = list(batches)
    with _config():
        try:
            client = Client(scheduler, timeout="10s")
        except OSError as exc:
            raise DaskError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
    futures = {}
    try:
        _init_worker(plan)  # the cases: shipped to the workers, and for the rows of failed tasks
        shared = client.scatter((plan, _WORKER["cases"]), broadcast=True)
        futures = {client.submit(batch_task, shared, b, retries=1, pure=False): b for b in batches}
        meanwhile()
        pending = as_completed(list(futures))
        while not pending.is_empty():
            if stops():
                raise Interrupted()
            for fut in pending.next_batch(block=False):
                on_batch(_rows(fut, futures[fut]))
            time.sleep(POLL_S / 4)
    except KeyboardInterrupt:
        client.cancel(list(futures))
        if plan.log_dir is not None:
            remove_partial_logs(plan.log_dir)
        raise
    finally:
        client.close()


@dataclass(frozen=True)
class Dask:
    """The Dask executor (run.batch.Executor): a running scheduler's workers, or a local
    cluster of jobs workers started for the run. logs_via: where logs are written (Plan)."""

    jobs: int
    scheduler: str | None = None
    logs_via: str = "auto"

    def plan_for(self, plan: Plan, run_dir: Path, run_hash: str) -> Plan:
        """The plan with this run's token for the workers (a remote worker writes logs only
        where it finds the token) and the log directory as an absolute path."""
        token = f"{run_hash}:{uuid.uuid4()}"
        atomic_write_text(plan.log_dir / TOKEN_FILE, token)  # where the workers look
        return replace(plan, log_dir=plan.log_dir.resolve(), logs_via=self.logs_via, token=token)

    def execute(
        self,
        plan: Plan,
        batches: Iterable[list[int]],
        on_batch: Callable[[Rows], None],
        notify: Callable[[str], None],
        stops: Callable[[], int],
        meanwhile: Callable[[], None],
    ) -> None:
        execute_dask(plan, batches, self.jobs, on_batch, notify, stops, meanwhile, self.scheduler)


def _rows(fut, batch: list[int]) -> Rows:
    """The batch's rows, or error rows with the reason when its task failed."""
    try:
        return fut.result()
    except Exception as exc:  # noqa: BLE001 - a failed task: its cases are errors
        why = f"its Dask task failed twice ({type(exc).__name__}: {exc})"
        cases = _WORKER["cases"]  # expanded in this process by execute_dask
        return [Finished(i, _error(cases[i], why)) for i in batch]
