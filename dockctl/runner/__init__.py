"""runner: a run directory's lifetime and where its batches run.

Owns the directory (directory: locked for one writer, fresh or unique), its state files
read back and checked (state), the journal of finished batches and its merge into the cases
table (journal), what is recorded (recording), which cases run (select), the batches (batch:
the executor protocol, a batch simulated and logged by the Worker that holds its run), a
run's worker processes (worker: the first forked as `dockctl run` starts, the serving loop),
the local executor (local) and the Dask one (dask, cluster), a plugin's conformance
(conformance), and the lifetime that ties them (lifetime: Run, Options). May
import campaign, sim, logs and report; nothing of search, api or cli, and it prints
nothing. Its names load with their modules, at first use: `dockctl run` imports
runner.worker to fork its first worker before anything heavy is loaded.
"""

from __future__ import annotations

import importlib
from typing import Any

_FROM = {
    "RunError": "directory",
    **dict.fromkeys(("Options", "Run"), "lifetime"),
    **dict.fromkeys(("AUTO_LOGS_UP_TO", "MAX_LOGS", "recording_notices"), "recording"),
    **dict.fromkeys(("select_failed", "select_ids"), "select"),
    "campaign_hash": "state",
}
__all__ = sorted(_FROM)


def __getattr__(name: str) -> Any:
    if name in _FROM:
        return getattr(importlib.import_module(f"dockctl.runner.{_FROM[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
