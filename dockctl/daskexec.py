"""Run a campaign's batches on a Dask cluster: a LocalCluster of `jobs` worker processes, or a
running scheduler (tcp://host:8786). The partition into batches is the local executor's, and
each batch is one task running the same code as a local worker process, so the cases are the
same bytes whichever executor ran them.

A task whose worker dies is rerun by the scheduler; a task that fails twice (its own error
once retried, or its workers dying) makes its cases `error` with the reason, as locally.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from typing import Any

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


def batch_task(plan: Plan, indices: list[int]) -> Rows:
    """One batch in a Dask worker: the local worker's code, the expanded campaign kept per
    worker for the plan it was given (the scattered plan is one object per worker)."""
    _init_worker(plan)
    return run_batch(indices)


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
    """Run the batches on Dask; on_batch gets each batch's rows as it finishes. A stop
    request cancels what has not finished and raises Interrupted."""
    try:
        import dask
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise DaskError(MISSING) from None
    batches = list(batches)
    cluster = None
    # fork: a local worker starts with this process's modules imported, as local workers do
    config = {
        "distributed.scheduler.allowed-failures": 1,
        "distributed.worker.multiprocessing-method": "fork",
    }
    with dask.config.set(config):
        try:
            if scheduler is None:
                cluster = LocalCluster(
                    n_workers=jobs, threads_per_worker=1, processes=True, dashboard_address=":0"
                )
                client = Client(cluster)
                client.register_plugin(_DieWithParent())  # workers restarted later too
                notify(f"dask: local cluster of {jobs} workers, dashboard {client.dashboard_link}")
            else:
                client = Client(scheduler, timeout="10s")
        except OSError as exc:
            raise DaskError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
    try:
        _init_worker(plan)  # the cases, for the rows of tasks that fail
        shared = client.scatter(plan, broadcast=True)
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
        if cluster is not None:
            cluster.close(timeout=2)


def _rows(fut, batch: list[int]) -> Rows:
    """The batch's rows, or error rows with the reason when its task failed."""
    try:
        return fut.result()
    except Exception as exc:  # noqa: BLE001 - a failed task: its cases are errors
        why = f"its Dask task failed twice ({type(exc).__name__}: {exc})"
        cases = _WORKER["cases"]  # expanded in this process by execute_dask
        return [Finished(i, _error(cases[i], why)) for i in batch]
