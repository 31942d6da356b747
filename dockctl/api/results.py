"""A run's directory read back (dockctl.open): its summary, its cases table and its logs."""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from dockctl.errors import EXIT_INTERRUPTED, LogError, exit_code
from dockctl.logs.read import inspect, read_series
from dockctl.report.table import Table
from dockctl.report.types import Summary
from dockctl.rundir import SUMMARY_JSON, TABLE
from dockctl.runner.directory import RunError
from dockctl.runner.state import read_summary, read_table


def open(run_dir: str | Path) -> RunResult:  # noqa: A001 - dockctl.open, beside builtins.open
    """A finished (or interrupted) run read from its directory.

    Parameters
    ----------
    run_dir : str or Path
        The run's directory (or its ``summary.json``).

    Returns
    -------
    RunResult

    Raises
    ------
    DockctlError
        The directory holds no dockctl run, or its summary or table is not one dockctl wrote.
    """
    directory = Path(run_dir)
    if directory.name == SUMMARY_JSON:
        directory = directory.parent
    result = RunResult(directory)
    result.summary  # noqa: B018 - read now: a directory that is no run fails here
    return result


@dataclass
class RunResult:
    """A run's directory, read: its summary, its cases table and its logs.

    Attributes
    ----------
    dir : Path
        The run's directory.
    file : str or None
        The campaign file it ran (as named), when this process ran it.
    interrupted : bool
        The run was stopped before every case finished (resume continues it).
    report_skipped : bool
        report.html was not drawn (a second Ctrl-C while it was); the summary is complete.
    """

    dir: Path
    file: str | None = None
    interrupted: bool = False
    report_skipped: bool = False

    @functools.cached_property
    def summary(self) -> Summary:
        """summary.json, checked to have the shape dockctl writes (report.types.Summary)."""
        try:
            return read_summary(self.dir)
        except FileNotFoundError:
            why = "no summary.json (is it a dockctl run directory?)"
            raise RunError(f"{self.dir}: {why}") from None

    @functools.cached_property
    def cases(self) -> pa.Table:
        """The cases table (cases.parquet): a row per case in index order, a typed column
        each. ``.to_pandas()`` gives a data frame; ``polars.from_arrow`` a polars one."""
        checked_table(self.dir).close()  # checked to be a table dockctl wrote
        return pq.read_table(self.dir / TABLE)

    @property
    def exit_code(self) -> int:
        """The command's exit code for this run: 130 interrupted, 3 a case in error, 2 a log
        that could not be written, 1 an expectation that failed, else 0."""
        if self.interrupted or self.report_skipped:
            return EXIT_INTERRUPTED
        return exit_code(self.summary)

    @property
    def success_rate(self) -> float | None:
        """The share of the cases that succeeded (None for none)."""
        return self.summary["aggregate"]["success_rate"]

    def failed(self) -> pa.Table:
        """The rows of the cases that did not succeed (errors included)."""
        cases = self.cases
        return cases.filter(pc.invert(pc.fill_null(cases["success"], False)))

    def log(self, case_id: str) -> Log:
        """A case's MCAP log, by its id or its ``cNNNN`` prefix.

        Raises
        ------
        DockctlError
            No such case, or the case has no log (``logs="failures"`` or ``"none"``).
        """
        ids = self.cases["id"].to_pylist()
        matches = [i for i, x in enumerate(ids) if x == case_id or x.split("_")[0] == case_id]
        if not matches:
            raise RunError(f"{self.dir}: no case {case_id!r}")
        row = self.cases.slice(matches[0], 1).to_pylist()[0]
        if row["log"] is None:
            why = row.get("log_error") or "the run kept no log of it (its logs option)"
            raise RunError(f"{self.dir}: case {row['id']} has no log: {why}")
        return Log(self.dir / row["log"])


@dataclass(frozen=True)
class Channel:
    """One channel of a log as columns: ``t`` (the mission's time [s]) and each field.

    ``channel["x"]`` is a field's numpy array; ``channel.to_pandas()`` a data frame indexed
    by ``t``.
    """

    topic: str
    columns: dict[str, np.ndarray]

    @property
    def t(self) -> np.ndarray:
        """The time base: seconds since the mission's start, one per message."""
        return self.columns["t"]

    @property
    def fields(self) -> list[str]:
        return [k for k in self.columns if k != "t"]

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.columns[name]
        except KeyError:
            raise LogError(f"{self.topic}: no field {name!r} (its fields: {self.fields})") from None

    def __len__(self) -> int:
        return len(self.t)

    def to_pandas(self) -> Any:
        import pandas as pd

        return pd.DataFrame({k: v for k, v in self.columns.items() if k != "t"}, index=self.t)


class Log:
    """A case's MCAP log read back: its channels as columns, its scenario and outcome."""

    def __init__(self, path: str | Path):
        self.path = Path(path)

    def __repr__(self) -> str:
        return f"Log({str(self.path)!r})"

    @functools.cached_property
    def _series(self) -> tuple[dict[str, dict[str, np.ndarray]], dict[str, Any]]:
        return read_series(self.path)

    @functools.cached_property
    def _inspected(self) -> dict[str, Any]:
        return inspect(self.path)

    @property
    def topics(self) -> list[str]:
        """Every channel of the log (the plot channels, the scene and the events)."""
        return [c["topic"] for c in self._inspected["channels"]]

    @property
    def scenario(self) -> dict[str, Any]:
        """The case's scenario, every field, as recorded in the log."""
        return self._series[1]

    @property
    def metadata(self) -> dict[str, dict[str, str]]:
        """The log's metadata records (scenario, case, dockctl, controller, outcome)."""
        return self._inspected["metadata"]

    def channel(self, topic: str) -> Channel:
        """A plot channel (``/vehicle/state``, ``/control/forces``, ``/docking``, ...) as
        columns with its time base ``t``.

        Raises
        ------
        LogError
            No such plot channel in dockctl's logs.
        """
        series = self._series[0]
        if topic not in series:
            raise LogError(f"{self.path}: no plot channel {topic!r} (its channels: {list(series)})")
        return Channel(topic, dict(series[topic]))


def checked_table(run_dir: Path) -> Table:
    """A run's cases table, checked to be one dockctl wrote (runner.state.read_table)."""
    try:
        return read_table(run_dir)
    except FileNotFoundError:
        raise RunError(f"{run_dir}: no cases table ({TABLE}): not a run directory") from None
