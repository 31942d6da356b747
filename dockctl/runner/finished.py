"""A finished run read back from its directory: its summary, and its summary files and report
rendered again (`dockctl report`)."""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path
from typing import Any

from dockctl.fsutil import atomic_file, check_output
from dockctl.report.html import write_report
from dockctl.report.summary import SUMMARY_FILES, write_summary
from dockctl.report.table import Table
from dockctl.rundir import REPORT, RESOLVED, SUMMARY_JSON
from dockctl.runner import state
from dockctl.runner.directory import RunError, lock


def rendered(
    directory: Path, write: bool = False, to: Path | None = None
) -> tuple[dict[str, Any], list[str]]:
    """The summary of the run in directory, and a notice for each line of its tracks left
    out; with write, its summary files and report.html rendered again in place; with to, its
    report written there (the run left as it is). A directory that is no run, or a summary
    edited into another shape, is a RunError; a file that cannot be written an OSError.
    Rewriting takes the run's lock: not while a dockctl run writes there."""
    if not write:
        return _rendered(directory, write, to)
    if not (directory / SUMMARY_JSON).is_file():
        raise RunError(f"{directory}: no summary.json (is it a dockctl run directory?)")
    held = lock(directory)
    try:
        return _rendered(directory, write, to)
    finally:
        os.close(held)


def _rendered(directory: Path, write: bool, to: Path | None) -> tuple[dict[str, Any], list[str]]:
    try:
        summary = state.read_summary(directory)
        table = state.read_table(directory)
        tracks, notices = state.read_report_tracks(directory, table)
    except FileNotFoundError as exc:
        missing = Path(exc.filename or SUMMARY_JSON).name
        raise RunError(f"{directory}: no {missing} (is it a dockctl run directory?)") from None
    detail = state.read_detail_cases(directory)
    campaign = directory / RESOLVED
    if to is not None:
        check_output(to)
    try:
        if write:
            write_summary(directory, summary, table, campaign)
            write_report(directory, summary, table, tracks, campaign, detail)
        if to is not None:
            write_report(directory, summary, table, tracks, campaign, detail, to=to)
    except (KeyError, TypeError, ValueError) as exc:  # an aggregate edited by hand
        raise not_a_summary(directory, exc) from None
    return summary, notices


def export_csv(directory: Path, to: Path) -> None:
    """The run's cases table written to `to` as CSV, a row group at a time (report.table)."""
    table = state.read_table(directory)
    check_output(to)
    with atomic_file(to) as f:
        text = io.TextIOWrapper(f, encoding="utf-8", newline="")
        write_csv(table, text)
        text.flush()
        text.detach()  # atomic_file closes f once it is synced


def not_a_summary(directory: Path, exc: Exception) -> RunError:
    """The error for a summary whose rows or aggregate are not what dockctl wrote."""
    what = f"{type(exc).__name__}: {exc}"
    return RunError(f"{directory / SUMMARY_JSON}: not a dockctl summary ({what})")


def rewritten(directory: Path) -> list[Path]:
    """The files `dockctl report --write` renders again in the run in directory."""
    return [directory / name for name in (*SUMMARY_FILES, REPORT)]


def write_csv(table: Table, out: io.TextIOBase) -> None:
    """The table as CSV (its columns but the index; bools as True/False, null empty),
    written a row group at a time."""
    names = [n for n in table.layout.schema.names if n != "index"]
    w = csv.writer(out, lineterminator="\n")
    w.writerow(names)
    for b in table.batches():
        cols = [b.column(n).to_pylist() for n in names]
        w.writerows(zip(*cols, strict=True))
