"""The journal of a run: what --resume reads back, with no row written twice.

Each finished batch's rows are written, as the batch finishes, as one Parquet file of the
cases table's layout under journal/ (numbered in the order written, fsynced, under its final
name only when whole). When the run finishes (or is interrupted), the table and the parts
are merged into cases.parquet (the cases in index order, a later row of a case replacing an
earlier one, in row groups of table.ROW_GROUP), and the parts are removed. So the table
itself is the journal of a run that stopped: a resumed run reads cases.parquet and any parts
after it, and its table has the same bytes as a run that never stopped.

What a run keeps in memory of its cases is the Ledger: a few flags a case, never its row.
"""

from __future__ import annotations

import os
import stat
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from dockctl.fsutil import atomic_file
from dockctl.report.table import ROW_GROUP, Layout, Table, TableError
from dockctl.rundir import PARTS, TABLE
from dockctl.runner.directory import JOURNAL_PART

NOTICES_SHOWN = 5  # parts skipped named one by one; the rest are counted
_WRITE = {"compression": "zstd", "use_dictionary": True, "write_statistics": True}
# a part is read once, by the merge (or a resume): lz4 without dictionaries writes in less
# than half zstd's time and reads in a fifth, at about the same size
_PART = {"compression": "lz4", "use_dictionary": False, "write_statistics": False}


def write_table(path: Path, batches, schema: pa.Schema, settings: dict = _WRITE) -> None:
    """Record batches written as one Parquet file at path, atomically (row groups of at most
    ROW_GROUP rows, cut at multiples of it so that the bytes depend on the rows alone)."""
    with atomic_file(path) as f, pq.ParquetWriter(f, schema, **settings) as w:
        for b in batches:
            w.write_batch(b, row_group_size=ROW_GROUP)


@dataclass
class Ledger:
    """Per case of a campaign of n cases: finished, succeeded, in error, with a log, with a
    log that could not be written; and which source (0 the table, k the k-th part) holds
    its row at which position, for the merge. Logged cases' log paths by index."""

    n: int
    done: np.ndarray = field(init=False)
    success: np.ndarray = field(init=False)
    error: np.ndarray = field(init=False)
    log_error: np.ndarray = field(init=False)
    source: np.ndarray = field(init=False)
    position: np.ndarray = field(init=False)
    logs: dict[int, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("done", "success", "error", "log_error"):
            setattr(self, name, np.zeros(self.n, bool))
        self.source = np.full(self.n, -1, np.int32)
        self.position = np.zeros(self.n, np.int32)

    def __len__(self) -> int:
        return int(self.done.sum())

    @property
    def succeeded(self) -> int:
        return int((self.done & self.success).sum())

    def add(self, rows: pa.RecordBatch | pa.Table, source: int) -> None:
        """The rows of one source: each replaces what the ledger held of its case."""
        i = rows.column("index").to_numpy()
        self.done[i] = True
        self.success[i] = rows.column("success").to_numpy(zero_copy_only=False)
        self.error[i] = _flags(pc.equal(rows.column("outcome"), "error"))
        self.log_error[i] = _flags(pc.is_valid(rows.column("log_error")))
        self.source[i], self.position[i] = source, np.arange(len(i))
        logged = _flags(pc.is_valid(rows.column("log")))
        for k in np.flatnonzero(logged):
            self.logs[int(i[k])] = str(rows.column("log")[int(k)])
        for k in np.flatnonzero(~logged):
            self.logs.pop(int(i[k]), None)

    def drop(self, indices: Sequence[int]) -> None:
        self.done[indices] = False
        for i in indices:
            self.logs.pop(i, None)

    def needs_no_run(self, run_dir: Path, retry_errors: bool) -> np.ndarray:
        """Which cases need no simulation: journalled, with their log (a full disk may have
        kept it from being written, a user deleted it), and not an error to retry."""
        out = self.done & ~self.log_error
        if retry_errors:
            out &= ~self.error
        for i, log in self.logs.items():
            out[i] &= (run_dir / log).is_file()
        return out

    def failed(self) -> np.ndarray:
        """The failed cases by index (a case in error has nothing to log)."""
        return np.flatnonzero(self.done & ~self.success & ~self.error)


def log_errors(rows: pa.RecordBatch) -> list[tuple[str, str]]:
    """(id, why) of the rows whose log could not be written."""
    bad = rows.filter(pc.is_valid(rows.column("log_error")))
    return list(zip(bad.column("id").to_pylist(), bad.column("log_error").to_pylist(), strict=True))


def _flags(a: pa.Array | pa.ChunkedArray) -> np.ndarray:
    return np.asarray(a.to_numpy(zero_copy_only=False), dtype=bool)


class Journal:
    """The sources of a run's rows (its table, then its parts), read back checked, and the
    parts this run appends."""

    def __init__(self, run_dir: Path, layout: Layout, n: int, selected: list[int] | None):
        self.dir, self.layout, self.n = run_dir, layout, n
        self.keep = None if selected is None else np.isin(np.arange(n), selected)
        self.ledger = Ledger(n)
        self.sources: list[Path] = []
        self.next_part = 0

    @property
    def parts(self) -> Path:
        return self.dir / PARTS

    def read(self) -> list[str]:
        """The table and the parts of an earlier run into the ledger; a notice for each
        source skipped (its cases run again)."""
        skipped = []
        names = sorted(_parts(self.parts))
        self.next_part = 1 + max((_number(p) for p in names), default=-1)
        for path in [p for p in (self.dir / TABLE,) if p.exists()] + names:
            if path != self.dir / TABLE and not _regular(path):  # a pipe would hang a read
                skipped.append(f"{path}: skipped, not a regular file (left as it is)")
                continue
            got = self._checked(path)
            if isinstance(got, str):
                skipped.append(f"{path}: skipped, {got}")
                continue
            self.sources.append(path)
            self.ledger.add(got, len(self.sources) - 1)
        if len(skipped) > NOTICES_SHOWN:
            more = len(skipped) - NOTICES_SHOWN
            skipped = [*skipped[:NOTICES_SHOWN], f"... and {more} more parts skipped"]
        return [*skipped, "the cases of skipped parts run again"] if skipped else []

    def _checked(self, path: Path) -> pa.Table | str:
        """The columns the ledger needs of a source, or why it does not count."""
        try:
            table = Table(path)
            if table.layout != self.layout:
                return "written by another run (its campaign, --seed or --set differ)"
            problem = table.problem(self.n)
            t = table.file.read(columns=["index", "success", "outcome", "log", "log_error"])
        except TableError as exc:
            return f"not a dockctl cases table ({exc})"
        except (OSError, pa.ArrowException) as exc:
            return f"not readable as Parquet ({exc})"
        i = t.column("index").to_numpy()
        if problem is None and len(i) and (i.min() < 0 or i.max() >= self.n):
            problem = "an index is not a case of this run"
        if problem is None and self.keep is not None and not self.keep[i].all():
            problem = "a case is not of this run's selection"
        return problem or t

    def append(self, rows: pa.RecordBatch) -> None:
        """A finished batch's rows, durable before the ledger counts them."""
        self.parts.mkdir(exist_ok=True)
        path = self.parts / f"{self.next_part:08d}.parquet"
        write_table(path, [rows], self.layout.schema, _PART)
        self.next_part += 1
        self.sources.append(path)
        self.ledger.add(rows, len(self.sources) - 1)

    def merge(self) -> None:
        """cases.parquet from every source, each finished case's latest row in index order;
        the parts then removed."""
        ledger = self.ledger
        wanted = np.flatnonzero(ledger.done)
        table = Table(self.sources[0]) if self.sources and self.sources[0].name == TABLE else None

        def rows(k: int, at: np.ndarray) -> pa.Table:
            if k == 0 and table is not None:
                return table.take(at)
            part = Table(self.sources[k])  # opened for this chunk only: 500 open parts
            try:  # would hold a hundred megabytes of buffers
                return part.take(at)
            finally:
                part.close()
                pa.default_memory_pool().release_unused()  # what the part's read held

        def chunks():
            for s in range(0, len(wanted), ROW_GROUP):
                idx = wanted[s : s + ROW_GROUP]
                pieces = []
                for k in np.unique(ledger.source[idx]):
                    pieces.append(
                        rows(int(k), np.sort(ledger.position[idx[ledger.source[idx] == k]]))
                    )
                t = pa.concat_tables(pieces)
                yield from t.take(pc.sort_indices(t.column("index"))).to_batches()

        try:
            write_table(self.dir / TABLE, chunks(), self.layout.schema)
        finally:
            if table is not None:
                table.close()  # the table replaced: its reader held the old file
            pa.default_memory_pool().release_unused()  # the writer's: 35 MB of a million rows
        if self.parts.is_dir():  # merged, or skipped with a notice: the table replaces them
            for path in filter(_regular, _parts(self.parts)):
                path.unlink()
            if not any(self.parts.iterdir()):
                self.parts.rmdir()
        self.sources = [self.dir / TABLE]
        ledger.source[wanted], ledger.position[wanted] = 0, np.arange(len(wanted))
        ledger.source[~ledger.done] = -1
        self.next_part = 0


def _parts(folder: Path) -> list[Path]:
    """The journal's parts in folder, by the names dockctl gives them (a user's own Parquet
    file there is neither read nor removed)."""
    if not folder.is_dir():
        return []
    return [p for p in folder.iterdir() if JOURNAL_PART.fullmatch(p.name)]


def _regular(path: Path) -> bool:
    """A regular file itself, not a link, a directory or a named pipe."""
    try:
        return stat.S_ISREG(os.lstat(path).st_mode)
    except OSError:
        return False


def _number(path: Path) -> int:
    try:
        return int(path.stem)
    except ValueError:
        return -1
