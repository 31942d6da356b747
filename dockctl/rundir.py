"""rundir: the name of every file of a run directory, in one place (docs/guide/outputs.md says
what each holds). Every package reads and writes them by these names; runner.directory owns
the directory itself (made, locked, cleared)."""

from __future__ import annotations

MANIFEST = "run.json"  # what the run is: its campaign's hash, logs, cases
RESOLVED = "campaign.yaml"  # the resolved campaign, every default filled in
TABLE = "cases.parquet"  # a row per finished case
PARTS = "journal"  # the rows of the batches finished since the table was last written
TRACKS = "tracks.jsonl"  # plan-view tracks of the logged cases, for the report
SUMMARY_JSON, SUMMARY_MD = "summary.json", "summary.md"
REPORT = "report.html"
LOGS = "logs"  # a case's MCAP log each
TOKEN_FILE = ".dockctl-run"  # in the log directory: proves a worker sees the run's directory
LOCK = ".dockctl-lock"  # locked by the run writing a directory
