"""runner: a run directory's lifetime and where its batches run.

Owns the directory (directory: names, lock, fresh or unique), its state files read back and
checked (state), the journal of finished batches and its merge into the cases table
(journal), what is recorded (recording), which cases run (select), the batches
(batch: the executor protocol, a batch simulated and logged), the local executor (local) and
the Dask one (dask), and the lifetime that ties them (lifetime: Run, Options,
run_campaign). May import campaign, sim, logs and report; nothing of cli, and it prints
nothing.
"""

from dockctl.runner.directory import LOCK, MANIFEST, PARTS, RESOLVED, TRACKS, RunError
from dockctl.runner.lifetime import Options, Run, run_campaign
from dockctl.runner.recording import AUTO_LOGS_UP_TO, MAX_LOGS, recording_notices
from dockctl.runner.select import select_failed, select_ids
from dockctl.runner.state import campaign_hash

__all__ = [
    "AUTO_LOGS_UP_TO",
    "MAX_LOGS",
    "PARTS",
    "LOCK",
    "MANIFEST",
    "RESOLVED",
    "TRACKS",
    "Options",
    "Run",
    "RunError",
    "campaign_hash",
    "recording_notices",
    "run_campaign",
    "select_failed",
    "select_ids",
]
