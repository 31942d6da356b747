"""Run a campaign's batches on a Dask cluster: a LocalCluster of `jobs` worker processes, or a
running scheduler (tcp://host:8786). The partition into batches is the local executor's, and
each batch is one task running the same code as a local worker process, so the cases are the
same bytes whichever executor ran them.

A local cluster runs in a child process of its own (runner.cluster). A task whose worker dies is
rerun by the scheduler; a task that fails twice (its own error once retried, its workers dying
or past its deadline) makes its cases `error` with the reason, as locally. A scheduler lost
mid-run is an interruption: the cases that finished are kept, --resume runs the rest.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import re
import signal
import time
import uuid
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import CancelledError
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from dockctl.campaign import Campaign
from dockctl.fsutil import atomic_write_text
from dockctl.rundir import TOKEN_FILE
from dockctl.runner.batch import Batch, Calls, Done, Plan, Worker, run_batch
from dockctl.runner.cluster import (
    CLOSE_S,
    MISSING,
    DaskError,
    dask_config,
    local_cluster,
    quiet_logs,
)
from dockctl.runner.local import (
    POLL_S,
    Interrupted,
    batch_deadline,
    remove_partial_logs,
)
from dockctl.runner.worker import discard as discard_forked

WORKERS_S = 10.0  # a scheduler with no worker by then is an error
FETCH_S = 10.0  # a finished task's result not fetched by then is on a worker that has gone
WORKER_WAIT_S = 120.0  # a run whose every worker is gone waits this long for one (--worker-wait)
POLL_EVERY_S = 1.0  # the scheduler is asked which workers it has, and what they run, this often


def batch_task(packed_plan: bytes, indices: Batch) -> Done:
    """One batch in a Dask worker: the local worker's code, with the campaign expanded once
    per worker and run. The plan travels with each task, pickled once by the client, rather
    than scattered once: a copy scattered to every worker is reduced to one by the scheduler's
    memory manager, and lost with that worker (and with it every task still to run)."""
    if not _HELD or _HELD[0][0] != packed_plan:
        _HELD[:] = [(packed_plan, Worker.of(pickle.loads(packed_plan)))]
    return run_batch(_HELD[0][1], indices)


_HELD: list[tuple[bytes, Worker]] = []  # batch_task's plan and its worker, in a Dask worker


@contextlib.contextmanager
def scheduler_address(
    scheduler: str | None, jobs: int, notify: Callable[[str], None]
) -> Iterator[Callable[[], str]]:
    """A function giving the scheduler's address: scheduler's, or a local cluster's (waited
    for), started on entry so that it starts and its workers load the core while dockctl
    reads the campaign files. A scheduler of the user's is checked when its address is asked
    for (before the run directory is made): it must answer and have a worker."""
    if scheduler is not None:

        def checked() -> str:
            _client(scheduler).close()
            return scheduler

        yield checked
        return
    with local_cluster(jobs, notify) as wait:
        yield wait


def execute_dask(
    plan: Plan,
    batches: Iterable[Batch],
    jobs: int,
    calls: Calls,
    scheduler: str | None = None,
    worker_wait_s: float = WORKER_WAIT_S,
) -> None:
    """Run the batches on Dask, at scheduler (or on a local cluster of jobs workers started
    for them); calls.on_batch gets each batch's rows as it finishes. A stop request cancels
    what has not finished and raises Interrupted, as a scheduler lost, or left without a
    worker for worker_wait_s, does."""
    discard_forked()  # Dask's workers run the cases
    on_batch, notify, stops = calls.on_batch, calls.notify, calls.stops
    if scheduler is None:
        with local_cluster(jobs, notify) as address:
            return execute_dask(plan, batches, jobs, calls, address(), worker_wait_s)
    try:
        from distributed import as_completed
    except ImportError:
        raise DaskError(MISSING) from None
    batches = list(batches)
    client = _client(scheduler)
    futures = {}
    try:
        here = Worker.of(plan)  # the cases, for the rows of failed tasks
        packed = pickle.dumps(plan)
        futures = {client.submit(batch_task, packed, b, retries=1, pure=False): b for b in batches}
        calls.meanwhile()
        deadlines = _Deadlines(client, futures, batch_deadline(plan), notify, worker_wait_s)
        pending, winding = as_completed(list(futures)), False
        while not pending.is_empty():
            if stops():
                raise Interrupted()
            if not winding and calls.enough():
                winding = _wind_down(client, futures)
            _collect(pending, futures, client, here, scheduler, deadlines, on_batch, winding)
            deadlines.check()
            time.sleep(POLL_S / 4)
    except (SchedulerLost, WorkersGone) as exc:
        notify(str(exc))
        if plan.log_dir is not None:
            remove_partial_logs(plan.log_dir)
        raise
    except KeyboardInterrupt:
        client.cancel(list(futures))
        if plan.log_dir is not None:
            remove_partial_logs(plan.log_dir)
        raise
    finally:
        with contextlib.suppress(Exception):  # a lost scheduler's client closes as it can
            client.close(timeout=CLOSE_S)


def _wind_down(client, futures) -> bool:
    """The run has its answer: the tasks not yet running are cancelled, those running are
    left to finish (a cancelled task would still run to its end on its worker, and could
    write its logs after the run had finished)."""
    running = {k for keys in client.processing().values() for k in keys}
    client.cancel([f for f in futures if not f.done() and f.key not in running])
    return True


def _collect(
    pending,
    futures,
    client,
    here: Worker,
    scheduler: str,
    deadlines: _Deadlines,
    on_batch,
    winding: bool = False,
) -> None:
    """The rows of the tasks that finished since last asked, to on_batch; a task whose result
    went with its worker back into pending (the scheduler runs it again). Winding down, the
    tasks cancelled by _wind_down are passed over."""
    for fut in pending.next_batch(block=False):
        if winding and fut.cancelled():
            continue
        if fut.cancelled() or client.status != "running":
            raise SchedulerLost(scheduler)
        done = None
        if fut.status in ("finished", "error"):  # not lost with a worker since
            missed_s = deadlines.missed.get(fut.key)
            done = _rows(
                fut, futures[fut], here, scheduler, min(FETCH_S, deadlines.wait_s), missed_s
            )
        if done is None:
            pending.add(fut)
        else:
            on_batch(done)
    if client.status != "running":
        raise SchedulerLost(scheduler)


class SchedulerLost(Interrupted):
    """The scheduler went away mid-run: the run stops as if interrupted (its finished cases
    kept; --resume, on either executor, runs the rest)."""

    def __init__(self, address: str) -> None:
        super().__init__(
            f"dask: lost the scheduler at {address}; the cases not finished are not recorded"
        )


class WorkersGone(Interrupted):
    """Every worker left the scheduler, and none came back in time: the run stops as if
    interrupted (a scheduler without workers holds its tasks for ever)."""

    def __init__(self, address: str, wait_s: float) -> None:
        super().__init__(
            f"dask: no worker at {address} for {wait_s:g} s; the cases not finished are not "
            "recorded (start workers, and --resume runs them)"
        )


# distributed's transports between processes (inproc:// is a scheduler inside this process)
SCHEMES = ("tcp", "tls", "ws", "wss", "ucx")


def _client(address: str) -> Any:
    """A client of the scheduler at address, which must answer and have workers (DaskError
    otherwise)."""
    from distributed import Client

    m = re.fullmatch(r"([a-z]+)://(\[[0-9a-fA-F:.]+\]|[A-Za-z0-9_.-]+):(\d{1,5})", address)
    if m is None or m.group(1) not in SCHEMES or not 0 < int(m.group(3)) < 65536:
        raise DaskError(
            f"--scheduler {address}: not a scheduler's address (tcp://HOST:PORT; "
            f"schemes {', '.join(SCHEMES)})"
        )
    quiet_logs()
    with dask_config():
        try:
            client = Client(address, timeout="10s")
        except OSError as exc:
            raise DaskError(f"--scheduler {address}: cannot connect ({exc})") from None
    try:
        client.wait_for_workers(1, timeout=WORKERS_S)
    except TimeoutError:
        client.close()
        raise DaskError(
            f"--scheduler {address}: no worker joined it within {WORKERS_S:g} s "
            f"(start some: dask worker {address})"
        ) from None
    return client


@dataclass(frozen=True)
class Dask:
    """The Dask executor (runner.batch.Executor): a running scheduler's workers, or a local
    cluster of jobs workers started for the run. logs_via: where logs are written (Plan)."""

    jobs: int
    scheduler: str | None = None
    logs_via: str = "auto"
    worker_wait_s: float = WORKER_WAIT_S

    def plan_for(self, plan: Plan, run_dir: Path, run_hash: str) -> Plan:
        """The plan with this run's token for the workers (a remote worker writes logs only
        where it finds the token) and the log directory as an absolute path."""
        token = f"{run_hash}:{uuid.uuid4()}"
        atomic_write_text(plan.log_dir / TOKEN_FILE, token)  # where the workers look
        return replace(plan, log_dir=plan.log_dir.resolve(), logs_via=self.logs_via, token=token)

    def in_process(self, campaign: Campaign) -> bool:
        return False

    def execute(self, plan: Plan, batches: Iterable[Batch], calls: Calls) -> None:
        execute_dask(plan, batches, self.jobs, calls, self.scheduler, self.worker_wait_s)


class _Deadlines:
    """A batch's task gets a local batch's deadline (runner.local.batch_deadline), counted from
    when the scheduler first shows it processing on a worker. A worker past it (stopped,
    hung) has its process killed by its nanny, which starts another; the scheduler counts it
    as a failure of the task, which runs once more, then its cases are errors, as locally."""

    def __init__(
        self,
        client: Any,
        futures: dict[Any, Batch],
        deadline_s: Callable[[int], float],
        notify: Callable[[str], None],
        wait_s: float = WORKER_WAIT_S,
    ) -> None:
        self.client, self.notify, self.wait_s = client, notify, wait_s
        self.alone_since: float | None = None  # when the scheduler was last seen without workers
        self.limit_s = {f.key: deadline_s(len(b)) for f, b in futures.items()}
        self.next_poll = time.monotonic() + POLL_EVERY_S
        self.seen: dict[tuple[Any, str], float] = {}  # (task, worker): when first processing
        self.killed: set[str] = set()  # workers past a deadline
        self.missed: dict[Any, float] = {}  # task: the deadline it missed [s]

    def check(self) -> None:
        now = time.monotonic()
        if now < self.next_poll:
            return
        self.next_poll = now + POLL_EVERY_S
        try:
            processing = self.client.processing()  # every worker's tasks: {} when none is left
        except OSError:  # CommClosedError: the scheduler went away while asked
            raise SchedulerLost(self.client.scheduler.address) from None
        self._alone(processing, now)
        for worker, keys in processing.items():
            for key in keys:
                since = self.seen.setdefault((key, worker), now)
                limit = self.limit_s.get(key)
                if limit is not None and now - since > limit and worker not in self.killed:
                    self.killed.add(worker)
                    self.missed[key] = limit
                    self.notify(
                        f"dask: worker {worker} has not finished a batch within its deadline "
                        f"of {limit:.0f} s (stopped? hung?); its nanny restarts it"
                    )
                    with contextlib.suppress(Exception):  # gone already, or no nanny
                        self.client.run(_kill_worker_process, workers=[worker], nanny=True)

    def _alone(self, processing: dict, now: float) -> None:
        """A notice when the last worker leaves and when one comes back; WorkersGone once
        none has for wait_s."""
        address = self.client.scheduler.address
        if processing:
            if self.alone_since is not None:
                self.notify(f"dask: a worker joined {address} again; the run goes on")
            self.alone_since = None
        elif self.alone_since is None:
            self.alone_since = now
            self.notify(
                f"dask: no worker is left at {address}; the run waits {self.wait_s:g} s for "
                "one (--worker-wait), then stops as interrupted"
            )
        elif now - self.alone_since > self.wait_s:
            raise WorkersGone(address, self.wait_s)


def _kill_worker_process(dask_worker: Any) -> None:
    """Run on a nanny: kill its worker's process (a stopped or hung one would not stop when
    asked to), which the nanny then replaces."""
    os.kill(dask_worker.process.pid, signal.SIGKILL)


def _rows(
    fut, batch: Batch, here: Worker, scheduler: str, fetch_s: float, missed_s: float | None
) -> Done | None:
    """The batch's rows, or error rows with the reason when its task failed (SchedulerLost
    when its result cannot be fetched; None when it does not come within fetch_s: the worker
    that holds it has gone, and the task is to run again). fetch_s is FETCH_S, or the run's
    worker wait where that is shorter: a run left without workers stops after the wait it was
    given, not after a fetch that cannot succeed."""
    try:
        return fut.result(timeout=fetch_s)
    except TimeoutError:
        return None
    except Exception as exc:  # noqa: BLE001 - a failed task: its cases are errors
        # cancelled (by a lost scheduler: dockctl cancels only when it stops), or finished but
        # its result not to be had
        if isinstance(exc, CancelledError) or (isinstance(exc, OSError) and fut.status != "error"):
            raise SchedulerLost(scheduler) from None
        why = f"its Dask task failed twice ({type(exc).__name__}: {exc})"
        if missed_s is not None:
            why = f"no result within the batch's deadline of {missed_s:.0f} s, twice"
        return Done.errors(here.plan, here.cases, batch, why)
