"""A worker process of this machine: the first worker of `dockctl run` forked as the command
starts, and the loop that serves a run's batches (every child starts as dockctl.child says).

A worker spends a second importing numba and loading the compiled core before it simulates
anything, and the command spends about as long loading its own modules (typer, pydantic,
pyarrow) before it has a campaign to give it. Forked first (start), the worker does the one
while the command does the other, on the other core: a one-mission run ends about that
second sooner. It is told its plan when the run starts (runner.local adopts it, take); a
command that runs nothing with it (in-process, on Dask, nothing left to run) ends it
(discard). This module imports nothing heavier than the standard library when it is loaded:
it runs before the rest of dockctl is.
"""

from __future__ import annotations

import os
import pickle
import struct
from typing import Any

from dockctl.child import as_child

_FORKED: list[tuple[Any, Any, Any]] = []  # (process, conn, results), until adopted


# --- the first worker, forked as the command starts ---------------------------------------------


def start() -> None:
    """Fork the first worker (where processes fork), its pipes kept for take()."""
    import multiprocessing as mp

    if "fork" not in mp.get_all_start_methods():
        return
    ctx = mp.get_context("fork")
    conn, child = ctx.Pipe()
    results, child_out = ctx.Pipe(duplex=False)
    args = (None, child, child_out, os.getpid())
    proc = ctx.Process(target=serve_in_child, args=args, daemon=True)
    proc.start()
    child.close()
    child_out.close()
    _FORKED.append((proc, conn, results))


def take() -> tuple[Any, Any, Any] | None:
    """The forked worker (process, conn, results) for a run's pool, once; else None."""
    return _FORKED.pop() if _FORKED else None


def discard() -> None:
    """End the forked worker if no run took it (one that runs in this process, or on Dask):
    its core would only compete for the cores."""
    if (forked := take()) is not None:
        proc, conn, results = forked
        proc.kill()
        proc.join()
        conn.close()
        results.close()


# --- serving a run's batches -------------------------------------------------------------------


def serve_in_child(plan: Any, conn: Any, out: Any, parent: int, cases: Any = None) -> None:
    """A worker process's body (see serve); its imports failing end it, and the pool, which
    sees it gone, runs its batch in another (the parent, which imports the same, says why)."""
    as_child(parent)
    try:
        from dockctl.runner.batch import Worker  # noqa: F401 - the run's modules, loaded here
    except BaseException:  # noqa: BLE001 - see the docstring
        os._exit(1)
    serve(plan, conn, out, cases)


def serve(plan: Any, conn: Any, out: Any, cases: Any = None) -> None:
    """A worker: simulate each batch it is sent on conn until it is sent None, each result
    written to out (see send). plan None: forked before the run existed (start), told its
    plan first; cases None: forked before the campaign was expanded, sent it next. A batch
    that escapes run_batch's own error handling (MemoryError, ...) ends the process."""
    try:
        from dockctl.runner.batch import Worker, run_batch
        from dockctl.sim.mission import warm

        warm()  # the compiled core, while the parent expands the campaign
        plan = conn.recv() if plan is None else plan
        worker = Worker(plan, conn.recv() if cases is None else cases)
        while (indices := conn.recv()) is not None:
            send(out, ("ok", run_batch(worker, indices)))
    except EOFError:
        pass
    except BaseException as exc:  # noqa: BLE001 - report, the parent decides
        send(out, ("failed", f"{type(exc).__name__}: {exc}"))
    finally:
        conn.close()
        out.close()


def send(out: Any, message: Any) -> None:
    """A message to the parent, framed by its length. The parent reads it without blocking
    (runner.local's _Worker.receive): a worker stopped halfway through writing cannot hang
    the run."""
    data = pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL)
    view = memoryview(struct.pack("<Q", len(data)) + data)
    while view:
        view = view[os.write(out.fileno(), view) :]
