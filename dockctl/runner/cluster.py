"""A Dask cluster for dockctl: its configuration, distributed's log lines kept quiet, and a
local cluster (a LocalCluster of `jobs` worker processes) hosted by a child process of its own
(_Host), so that it starts while dockctl loads the campaign and its workers are forked with
the compiled core loaded. runner.dask runs the batches on it, or on a user's scheduler.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import select
import signal
import sys
import time
from collections.abc import Callable, Iterator
from typing import Any, NoReturn

from dockctl.child import as_child, die_with_parent
from dockctl.errors import DockctlError
from dockctl.runner.worker import discard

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


def dask_config() -> Any:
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
    discard()  # the cluster's workers run the cases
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
        as_child(parent)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        from dockctl.sim.mission import warm

        warm()  # once, here: the workers are forked from this process
        from distributed import Client, LocalCluster

        dask_config()  # for good in this process: for workers restarted later too
        cluster = LocalCluster(
            n_workers=jobs,
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",
            silence_logs=_SILENT,  # in its workers too: a closing one's heartbeat traceback
        )
        quiet_logs()  # after the cluster, which sets its own level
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


_SILENT = False if os.environ.get("DOCKCTL_DEBUG") else logging.CRITICAL + 1


def quiet_logs() -> None:
    """distributed's log lines silenced (its loggers share one handler), and asyncio's, which
    reports the client's own tasks that a closing client ends: what goes wrong, dockctl says
    itself; DOCKCTL_DEBUG=1 keeps them."""
    if not os.environ.get("DOCKCTL_DEBUG"):
        for handler in logging.getLogger("distributed").handlers:
            handler.setLevel(logging.CRITICAL + 1)
        logging.getLogger("asyncio").setLevel(logging.CRITICAL + 1)
