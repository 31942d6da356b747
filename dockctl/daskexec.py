"""Run a campaign's batches on a Dask cluster: a LocalCluster of `jobs` worker processes, or a
running scheduler (tcp://host:8786). The partition into batches is the local executor's, and
each batch is one task running the same code as a local worker process, so the cases are the
same bytes whichever executor ran them.

A task whose worker dies is rerun by the scheduler; a task that fails twice (its own error
once retried, or its workers dying) makes its cases `error` with the reason, as locally.
"""

from __future__ import annotations

import contextlib
import logging
import time
from collections.abc import Callable, Iterable, Iterator
from typing import Any

from dockctl.campaign import Cases
from dockctl.errors import DockctlError
from dockctl.executor import (
    _WORKER,
    POLL_S,
    Finished,
    Interrupted,
    Plan,
    Rows,
    _error,
    _init_worker,
    die_with_parent,
    remove_partial_logs,
    run_batch,
)

# A worker's own monitors share the cores with the simulation: the statistical profiler (a
# stack sample every 10 ms), the event loop's tick check and memory and system sampling. A
# local cluster runs a batch a task, seconds long, and needs none of them that often.
QUIET = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
}
MISSING = "--executor dask needs dask and distributed: pip install 'dockctl[dask]'"


class DaskError(DockctlError):
    """dask or distributed is not installed, or the scheduler cannot be reached."""


try:
    from distributed import WorkerPlugin
except ImportError:  # the optional extra is missing: execute_dask says so
    WorkerPlugin = object


class _DieWithParent(WorkerPlugin):
    """A local cluster's workers die with the dockctl that started them (never set on a
    cluster's own workers: their lifetime is theirs)."""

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


def _warm() -> None:
    from dockctl.sim.mission import warm

    warm()


def _config() -> Any:
    import dask

    # fork: a local worker starts with this process's modules imported, as local workers do
    config = {
        "distributed.scheduler.allowed-failures": 1,
        "distributed.worker.multiprocessing-method": "fork",
        **QUIET,
    }
    return dask.config.set(config)


@contextlib.contextmanager
def local_cluster(jobs: int, notify: Callable[[str], None]) -> Iterator[str]:
    """A LocalCluster of jobs worker processes (a thread each) for the time of the with
    block, its scheduler's address yielded. The workers load the compiled core at once, while
    the caller goes on (loading the campaign, say): start it as early as possible."""
    try:
        from distributed import Client, LocalCluster, fire_and_forget
    except ImportError:
        raise DaskError(MISSING) from None
    # a warm-up still running when the cluster closes (a campaign file with a mistake) is
    # cancelled, which is nothing to warn about
    logging.getLogger("distributed.worker.state_machine").setLevel(logging.ERROR)
    with _config():
        cluster = LocalCluster(
            n_workers=jobs, threads_per_worker=1, processes=True, dashboard_address=":0"
        )
    try:
        with Client(cluster) as client:
            client.register_plugin(_DieWithParent())  # workers restarted later too
            for w in client.scheduler_info()["workers"]:  # while the caller goes on
                fire_and_forget(client.submit(_warm, workers=[w], pure=False))
            notify(f"dask: local cluster of {jobs} workers, dashboard {client.dashboard_link}")
        yield cluster.scheduler_address
    finally:
        cluster.close(timeout=2)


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
            return execute_dask(plan, batches, jobs, on_batch, notify, stops, meanwhile, address)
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


def _rows(fut, batch: list[int]) -> Rows:
    """The batch's rows, or error rows with the reason when its task failed."""
    try:
        return fut.result()
    except Exception as exc:  # noqa: BLE001 - a failed task: its cases are errors
        why = f"its Dask task failed twice ({type(exc).__name__}: {exc})"
        cases = _WORKER["cases"]  # expanded in this process by execute_dask
        return [Finished(i, _error(cases[i], why)) for i in batch]
