"""child: how every child process of dockctl starts (a run's workers, a search's, a plugin's
probe, the report's figure processes, a local Dask cluster's host), and the start method
they are made with. It imports nothing of dockctl's: `dockctl run` forks its first worker
before anything else is loaded."""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import sys
from typing import Any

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


def as_child(parent: int | None = None) -> None:
    """Every worker's start: it dies with its parent, which alone decides when a run stops
    (SIGINT ignored) and ends it by SIGTERM (its default: no clean-up to run)."""
    die_with_parent(parent)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def context() -> Any:
    """multiprocessing's context for workers: fork where processes fork (the parent's loaded
    modules and expanded campaign come for free), else spawn."""
    import multiprocessing as mp

    return mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
