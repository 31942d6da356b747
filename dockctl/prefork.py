"""`dockctl run`'s first worker process, forked as the command starts.

A worker spends a second importing numba and loading the compiled core before it simulates
anything, and the command spends about as long loading its own modules (typer, pydantic,
pyarrow) before it has a campaign to give it. Forked first, the worker does the one while the
command does the other, on the other core: a one-mission run ends about that second sooner.
It is told its plan when the run starts (run.local adopts it as its first worker); a command
that runs nothing with it (in-process, on Dask, nothing left to run) leaves it to end with the
command. This module imports nothing of dockctl's: it runs before any of it is loaded.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import sys
from typing import Any

_FORKED: list[tuple[Any, Any, Any]] = []  # (process, conn, results), until adopted
_PR_SET_PDEATHSIG = 1  # prctl's option, from <linux/prctl.h>


def die_with_parent(parent: int | None = None) -> None:
    """Have the kernel kill this process when its parent dies (Linux's PR_SET_PDEATHSIG): a
    worker of a killed dockctl must not go on writing into a run directory that a resumed
    run now owns. parent: the parent's pid, if known, to catch a parent that died first."""
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    if parent is not None and os.getppid() != parent:
        os._exit(1)


def start() -> None:
    """Fork the first worker (where processes fork), its pipes kept for take()."""
    import multiprocessing as mp

    if "fork" not in mp.get_all_start_methods():
        return
    ctx = mp.get_context("fork")
    conn, child = ctx.Pipe()
    results, child_out = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_serve, args=(child, child_out, os.getpid()), daemon=True)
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


def _serve(conn: Any, out: Any, parent: int) -> None:
    die_with_parent(parent)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides when a run stops
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:
        from dockctl.runner.local import serve
    except BaseException:  # noqa: BLE001 - the parent, which imports the same, says why
        os._exit(1)  # and the pool, which sees this worker gone, runs its batch in another
    serve(None, conn, out)
